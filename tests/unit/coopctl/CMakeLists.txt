if(TARGET coop_coopctl_core)
  coop_add_unit_test(coop_coopctl_test SOURCES team_plan_test.cpp supervisor_test.cpp faults_test.cpp
                     LIBS coop_coopctl_core)
  target_compile_definitions(coop_coopctl_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
if(TARGET coop_coopctl_latency_stats)
  coop_add_unit_test(coop_coopctl_latency_stats_test SOURCES latency_stats_test.cpp
                     LIBS coop_coopctl_latency_stats)
endif()
if(TARGET coop_coopctl_rate)
  coop_add_unit_test(coop_coopctl_rate_test SOURCES rate_meter_test.cpp LIBS coop_coopctl_rate)
endif()
if(TARGET coop_coopctl_report)
  coop_add_unit_test(coop_coopctl_compare_test SOURCES compare_test.cpp campaign_test.cpp
                     LIBS coop_coopctl_report)
endif()
if(TARGET coop_coopctl_sweep)
  coop_add_unit_test(coop_coopctl_sweep_test SOURCES sweep_test.cpp team_plan_qos_test.cpp
                     LIBS coop_coopctl_sweep coop_coopctl_core)
endif()
if(TARGET coop_coopctl_scale)
  coop_add_unit_test(coop_coopctl_scale_test SOURCES scale_stats_test.cpp LIBS coop_coopctl_scale)
  target_compile_definitions(coop_coopctl_scale_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
if(TARGET coop_coopctl_hosts)
  coop_add_unit_test(coop_coopctl_hosts_test SOURCES host_placement_test.cpp
                     LIBS coop_coopctl_hosts coop_coopctl_core)
endif()
