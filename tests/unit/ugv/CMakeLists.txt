# The UGV driver (agents/ugv, built with the agents when COOP_WITH_DDS=ON), driven against the
# simulator's models. Without either there is nothing to test here.
if(TARGET coop_ugv_core AND TARGET coop_sim_model)
  coop_add_unit_test(coop_ugv_test
    SOURCES
      driver_test.cpp
      closed_loop_test.cpp
    LIBS coop_ugv_core coop_sim_model)
  # Unity batches: both test files define a file-local kPi.
  set_source_files_properties(closed_loop_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()
if(TARGET coop_ugv_core)
  coop_add_unit_test(coop_ugv_step_plan_test SOURCES step_plan_test.cpp LIBS coop_ugv_core)
  # Own binary: it replaces the global operator new to count allocations.
  coop_add_unit_test(coop_ugv_no_alloc_test SOURCES no_alloc_test.cpp LIBS coop_ugv_core coop_test_alloc_counter)
endif()
