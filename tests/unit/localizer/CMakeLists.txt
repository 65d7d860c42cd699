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
