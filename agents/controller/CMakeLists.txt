# coop_controller_core: the controller's behaviour without DDS (tests drive it directly).
add_library(coop_controller_core STATIC controller_core.cpp task_controller.cpp)
target_include_directories(coop_controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_controller_core PUBLIC coop_control coop_runtime)
coop_project_target(coop_controller_core)

# coop_mission_io: mission <-> IDL / scenario translators, shared with coop_mission and coopctl.
add_library(coop_mission_io STATIC mission_io.cpp)
target_include_directories(coop_mission_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_mission_io PUBLIC coop_control coop_scenario coop_idl)
coop_project_target(coop_mission_io)

add_executable(coop_controller main.cpp)
target_link_libraries(coop_controller PRIVATE coop_controller_core coop_mission_io coop_dds
                                              coop_scenario)
coop_project_target(coop_controller)
