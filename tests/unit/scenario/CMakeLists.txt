coop_add_unit_test(coop_scenario_test SOURCES scenario_test.cpp scenario_qos_test.cpp
                   scenario_hosts_test.cpp
                   LIBS coop_scenario)
# Unity batches: the two QoS and hosts test files each define a file-local kTeam.
set_source_files_properties(scenario_hosts_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
