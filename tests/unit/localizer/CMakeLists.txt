# The localizer's core library is built with the agents (COOP_WITH_DDS=ON); without it there is
# nothing to test here.
if(NOT TARGET coop_localizer_core)
  return()
endif()
coop_add_unit_test(coop_localizer_test
  SOURCES
    assignment_test.cpp
    geometry_test.cpp
    input_watch_test.cpp
    localizer_config_test.cpp
    localizer_input_test.cpp
    scenario.cpp
    scenario_test.cpp
  LIBS coop_localizer_core)
# Unity batches: the test files define their own file-local kPi.
set_source_files_properties(scenario_test.cpp sim_team_test.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# The localizer on the simulator's data: the shipped noisy scenario run by the simulator model
# library, the UAV flown by the real autopilot and the UGVs driven by the real on-board driver
# (whose odometry the localizer reads). Still no DDS.
if(TARGET coop_sim_scenario AND TARGET coop_uav_core AND TARGET coop_ugv_core)
  coop_add_unit_test(coop_localizer_sim_test
    SOURCES
      scenario.cpp
      sim_team_test.cpp
    LIBS coop_localizer_core coop_sim_scenario coop_uav_core coop_ugv_core)
  target_compile_definitions(coop_localizer_sim_test PRIVATE
    COOP_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/launch_scripts/scenarios")
endif()
