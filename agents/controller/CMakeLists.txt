# coop_controller_core: the controller's behaviour without DDS (tests drive it directly).
add_library(coop_controller_core STATIC controller_core.cpp task_controller.cpp)
target_include_directories(coop_controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_controller_core PUBLIC coop_control)
coop_project_target(coop_controller_core)

add_executable(coop_controller main.cpp mission_io.cpp)
target_link_libraries(coop_controller PRIVATE coop_controller_core coop_dds coop_scenario)
coop_project_target(coop_controller)
