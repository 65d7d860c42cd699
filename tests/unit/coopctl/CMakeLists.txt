if(TARGET coop_coopctl_core)
  coop_add_unit_test(coop_coopctl_test SOURCES team_plan_test.cpp supervisor_test.cpp
                     LIBS coop_coopctl_core)
endif()
if(TARGET coop_coopctl_rate)
  coop_add_unit_test(coop_coopctl_rate_test SOURCES rate_meter_test.cpp LIBS coop_coopctl_rate)
endif()
