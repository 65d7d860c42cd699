# Layers point one way: control (Eigen only) <- dds/runtime (Fast DDS, spdlog) <- sim, agents.
if(NOT "control" IN_LIST COOP_SKIP_DIRS)
  add_subdirectory(control)
endif()
add_subdirectory(runtime)
add_subdirectory(scenario)
if(COOP_WITH_DDS)
  add_subdirectory(dds)
endif()
