# coop_sim: the simulator process (DDS wiring around coop_sim_model).
add_library(coop_sim_scenario STATIC scenario_world.cpp)
target_include_directories(coop_sim_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_sim_scenario PUBLIC coop_sim_model coop_scenario)
coop_project_target(coop_sim_scenario)

add_executable(coop_sim main.cpp sim_node.cpp)
target_link_libraries(coop_sim PRIVATE coop_sim_scenario coop_dds)
coop_project_target(coop_sim)
