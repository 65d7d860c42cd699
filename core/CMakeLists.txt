# Layers point one way: control (Eigen only) <- dds/runtime (Fast DDS, spdlog) <- sim, agents.
add_subdirectory(control)
add_subdirectory(runtime)
if(COOP_WITH_DDS)
  add_subdirectory(dds)
endif()
