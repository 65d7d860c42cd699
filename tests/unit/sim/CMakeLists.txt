# Unit tests of the world simulator models (coop_sim_model, no DDS).
coop_add_unit_test(coop_sim_unit_tests
  SOURCES
    camera_test.cpp
    config_test.cpp
    contact_test.cpp
    laser_test.cpp
    quadrotor_test.cpp
    random_test.cpp
    sensors_test.cpp
    ugv_test.cpp
    world_test.cpp
  LIBS coop_sim_model)
# Unity batches: ugv_test.cpp and quadrotor_test.cpp each define a file-local kDt, laser_test.cpp
# and world_test.cpp a kPi.
set_source_files_properties(ugv_test.cpp world_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# The simulated camera against the control library's projection (control.md 1.3), once the
# library exists.
if(TARGET coop_control)
  coop_add_unit_test(coop_sim_camera_projection_test
    SOURCES camera_projection_test.cpp
    LIBS coop_sim_model coop_control)
endif()

# The scenario file's mapping onto the world configuration (coop_sim_scenario).
if(TARGET coop_sim_scenario)
  coop_add_unit_test(coop_sim_scenario_test
    SOURCES scenario_world_test.cpp
    LIBS coop_sim_scenario)
endif()
