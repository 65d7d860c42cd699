coop_add_unit_test(coop_control_test
  SOURCES
    camera_test.cpp
    closed_loop_test.cpp
    controller_test.cpp
    formation_test.cpp
    generalized_inverse_test.cpp
    guards_test.cpp
    primary_task_test.cpp
  LIBS coop_control)

# Its own binary: it replaces the global operator new to count allocations in control_step().
coop_add_unit_test(coop_control_no_alloc_test SOURCES no_alloc_test.cpp LIBS coop_control coop_test_alloc_counter)
