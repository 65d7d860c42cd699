coop_add_unit_test(coop_mcap_test
  SOURCES mcap_round_trip_test.cpp mcap_truncation_test.cpp omgidl_test.cpp cdr_test.cpp
  LIBS coop_mcap)
target_compile_definitions(coop_mcap_test PRIVATE COOP_IDL_DIR="${CMAKE_SOURCE_DIR}/idl")

# The recorder's behaviour class needs no DDS, but it lives with the agents (DDS builds only).
if(TARGET coop_recorder)
  coop_add_unit_test(coop_recorder_test SOURCES recorder_test.cpp LIBS coop_recorder)
endif()
