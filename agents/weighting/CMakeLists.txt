add_library(coop_weighting_core STATIC weighting_gain.cpp)
target_include_directories(coop_weighting_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_weighting_core PUBLIC Eigen3::Eigen)
coop_project_target(coop_weighting_core)

add_executable(coop_weighting main.cpp)
target_link_libraries(coop_weighting PRIVATE coop_weighting_core coop_controller_core coop_mission_io
                                             coop_dds)
coop_project_target(coop_weighting)
