add_executable(coop_mission main.cpp ${CMAKE_SOURCE_DIR}/agents/controller/mission_io.cpp)
target_include_directories(coop_mission PRIVATE ${CMAKE_SOURCE_DIR}/agents/controller)
target_link_libraries(coop_mission PRIVATE coop_dds coop_scenario coop_control)
coop_project_target(coop_mission)
