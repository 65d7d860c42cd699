coop_add_unit_test(coop_monitor_test SOURCES team_monitor_test.cpp LIBS coop_monitor_core)
coop_add_unit_test(coop_controller_core_test SOURCES controller_core_test.cpp
                   LIBS coop_controller_core)
coop_add_unit_test(coop_weighting_test SOURCES weighting_gain_test.cpp LIBS coop_weighting_core)
if(TARGET coop_mission_io)
  coop_add_unit_test(coop_mission_io_test SOURCES mission_io_test.cpp LIBS coop_mission_io)
endif()
