# The UAV autopilot (agents/uav, built with the agents when COOP_WITH_DDS=ON), flown against the
# simulator's models. Without either there is nothing to test here.
if(TARGET coop_uav_core AND TARGET coop_sim_model)
  coop_add_unit_test(coop_uav_test
    SOURCES
      autopilot_test.cpp
      closed_loop_test.cpp
    LIBS coop_uav_core coop_sim_model)
endif()
if(TARGET coop_uav_core)
  # Own binary: it replaces the global operator new to count allocations.
  coop_add_unit_test(coop_uav_no_alloc_test SOURCES no_alloc_test.cpp LIBS coop_uav_core coop_test_alloc_counter)
endif()
