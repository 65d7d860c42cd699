# World simulator. Owned by issue 4.
# coop_sim_model: the physics, sensor and world models (Eigen only, no DDS). The coop_sim
# process that wraps it is added by the DDS layer.
add_library(coop_sim_model STATIC
  src/geometry.cpp
  src/quadrotor.cpp
  src/random.cpp
  src/sensors.cpp
  src/ugv.cpp
  src/wind.cpp
  src/world.cpp
  src/world_config.cpp)
# Unity batches: these define their own file-local pi constants.
set_source_files_properties(src/sensors.cpp src/ugv.cpp src/wind.cpp src/world_config.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(coop_sim_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_sim_model PUBLIC Eigen3::Eigen)
coop_project_target(coop_sim_model)

# The coop_sim process (DDS), owned by the foundation/lead.
if(COOP_WITH_DDS)
  add_subdirectory(app)
endif()
