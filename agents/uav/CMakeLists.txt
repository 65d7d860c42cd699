# coop_uav_core: the autopilot (Eigen only: no DDS, no logging, no simulator), driven by plain
# structs so tests fly it without a bus. coop_uav: the thin DDS process around it, with the
# IDL <-> core translators.
add_library(coop_uav_core STATIC
  autopilot.cpp
  x_mixer.cpp)
target_include_directories(coop_uav_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_uav_core PUBLIC Eigen3::Eigen)
coop_project_target(coop_uav_core)

add_executable(coop_uav main.cpp uav_node.cpp uav_translate.cpp)
target_link_libraries(coop_uav PRIVATE coop_uav_core coop_dds)
coop_project_target(coop_uav)
