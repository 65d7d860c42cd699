coop_add_unit_test(coop_scenario_test SOURCES scenario_test.cpp scenario_qos_test.cpp
                   scenario_hosts_test.cpp
                   LIBS coop_scenario)
