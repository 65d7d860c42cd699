# Tests that use DDS. Label "dds": in-process participants. Label "process": real coop
# processes. Every one runs through isolated.sh: as root it gets a fresh network namespace with
# only a loopback interface, so test traffic cannot reach a real interface even by mistake.
add_library(coop_test_process STATIC support/process.cpp)
target_include_directories(coop_test_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(coop_test_process PUBLIC COOP_BIN_DIR="${CMAKE_BINARY_DIR}")
coop_project_target(coop_test_process)

set(COOP_ISOLATED ${CMAKE_CURRENT_SOURCE_DIR}/isolated.sh)

function(coop_add_dds_test name label)
  cmake_parse_arguments(ARG "SERIAL" "PARALLEL" "SOURCES;LIBS;DEPENDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} coop_test_process GTest::gtest
                                        GTest::gtest_main)
  set_property(TARGET ${name} PROPERTY CROSSCOMPILING_EMULATOR ${COOP_ISOLATED})
  coop_project_target(${name})
  if(ARG_DEPENDS)
    add_dependencies(${name} ${ARG_DEPENDS})
  endif()
  # SERIAL: timing-sensitive tests (failover gap, real-time team runs) run alone, not beside
  # others. PARALLEL <gtest filter>: of a SERIAL binary, the cases that do not depend on timing
  # (lockstep runs: sim time waits for every agent) and may share the machine with other tests.
  set(serial FALSE)
  if(ARG_SERIAL)
    set(serial TRUE)
  endif()
  if(ARG_PARALLEL)
    # COST: ctest starts the costliest tests first; without it (a fresh clone has no
    # CTestCostData.txt) the lockstep runs would start in test order, late, one beside the other
    # instead of beside the quick tests.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${ARG_PARALLEL}"
                         PROPERTIES LABELS ${label} TIMEOUT 300 COST 100)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${ARG_PARALLEL}"
                         PROPERTIES LABELS ${label} TIMEOUT 300 RUN_SERIAL ${serial})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${label} TIMEOUT 300 RUN_SERIAL ${serial})
  endif()
endfunction()

coop_add_dds_test(dds_topics_test dds SOURCES dds_topics_test.cpp LIBS coop_dds)
coop_add_dds_test(hosts_participant_test dds SOURCES hosts_participant_test.cpp LIBS coop_dds)
coop_add_dds_test(agent_process_test process SOURCES agent_process_test.cpp LIBS coop_runtime
                  DEPENDS coop_heartbeat coop_monitor)

# The network rule, proven: inside a namespace with a veth pair routed like a real NIC, the
# default profile sends nothing on the veth, while Fast DDS's builtin transports do.
add_test(NAME network_no_leak
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/network_no_leak_test.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(network_no_leak PROPERTIES LABELS "process;netns" SKIP_RETURN_CODE 77
                     TIMEOUT 120)

# One team over three hosts (network namespaces on a bridge, tc netem): coopctl host on each,
# one coopctl launch, discovery servers with one killed and restarted mid-run (README "Several
# hosts").
add_test(NAME hosts_netns
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hosts_netns_test.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(hosts_netns PROPERTIES LABELS "process;netns" SKIP_RETURN_CODE 77
                     TIMEOUT 240 RUN_SERIAL TRUE)

# The simulator process.
add_executable(truth_dump truth_dump.cpp)
target_link_libraries(truth_dump PRIVATE coop_dds)
coop_project_target(truth_dump)
coop_add_dds_test(sim_process_test process SOURCES sim_process_test.cpp
                  DEPENDS coop_sim truth_dump)

# /dev/shm and participant ids over hundreds of kill -9's: the measuring tool (run by hand
# through launch_scripts/shm_kill_campaign.sh) and a short campaign of it as a test.
add_executable(shm_kill_campaign shm_kill_campaign.cpp)
target_link_libraries(shm_kill_campaign PRIVATE coop_dds coop_test_process)
coop_project_target(shm_kill_campaign)
coop_add_dds_test(shm_reclaim_test process SERIAL SOURCES shm_reclaim_test.cpp
                  DEPENDS shm_kill_campaign coop_monitor)

# The controller process against a stub team: failover, scheme switch, fallbacks.
coop_add_dds_test(controller_process_test process SERIAL SOURCES controller_process_test.cpp
                  LIBS coop_dds DEPENDS coop_controller)

# The robot agents against the simulator: lockstep determinism (dynamic and ideal kinematics),
# realtime tracking, safe behaviour without commands, start-up failures.
coop_add_dds_test(robot_agents_test process SERIAL PARALLEL "*Lockstep*"
                  SOURCES robot_agents_test.cpp LIBS coop_dds
                  DEPENDS coop_sim coop_uav coop_ugv truth_dump)

# Bad input never hurts: NaN/Inf, absurd, future-stamped and wrong-id samples on every command
# and estimate topic, injected into the real simulator, robot agents, controller, weighting and
# localizer: refused, counted, never applied, one warning per unknown id.
coop_add_dds_test(bad_input_test process SERIAL SOURCES bad_input_test.cpp LIBS coop_dds
                  DEPENDS coop_sim coop_uav coop_ugv coop_controller coop_weighting coop_localizer)

# The whole team through coopctl (label "team": minutes, not seconds).
coop_add_dds_test(team_test team SERIAL
                  PARALLEL "Team.PaperSim*:Team.*Lockstep*"
                  SOURCES team_test.cpp LIBS coop_dds coop_proto
                  DEPENDS coopctl coop_sim coop_controller coop_weighting coop_mission coop_uav
                          coop_ugv coop_localizer coop_record)
target_compile_definitions(team_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# coopctl topic echo / hz, mission (live, survives a controller restart) and export on a team.
# All serial, the lockstep fault campaign too: beside another test it failed 2 of 6 suite runs
# (a process killed while pushing into a peer's shared-memory port leaves that port's mutex
# locked, Fast DDS 2.9 stalls 1 s on each push to it, and the loaded run ended before its third
# fault); alone it passed 4 of 4.
coop_add_dds_test(coopctl_tools_test team SERIAL
                  SOURCES coopctl_tools_test.cpp
                  DEPENDS coopctl coop_sim coop_controller coop_weighting coop_mission coop_uav
                          coop_ugv coop_localizer coop_record)
target_compile_definitions(coopctl_tools_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(${CMAKE_CURRENT_SOURCE_DIR}/mcap_tests.cmake)

# The localizer process against the unit tests' synthetic scenario, published over DDS.
if(TARGET coop_localizer)
  coop_add_dds_test(localizer_process_test process
                    SOURCES localizer_process_test.cpp
                            ${CMAKE_SOURCE_DIR}/tests/unit/localizer/scenario.cpp
                    LIBS coop_dds coop_localizer_core
                    DEPENDS coop_localizer)
  target_include_directories(localizer_process_test PRIVATE
                             ${CMAKE_SOURCE_DIR}/tests/unit/localizer)
endif()

# `coopctl latency` on a 5 s lockstep recording of the whole team, and bad input (issue 9).
coop_add_dds_test(latency_process_test process SOURCES latency_process_test.cpp
                  LIBS coop_dds coop_proto
                  DEPENDS coopctl coop_sim coop_controller coop_weighting coop_mission coop_uav
                          coop_ugv coop_localizer coop_record)
target_compile_definitions(latency_process_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# `coopctl bench` smoke run: a few pings per implementation (label bench; skips without ddsperf).
coop_add_dds_test(bench_smoke_test bench SERIAL SOURCES bench_smoke_test.cpp LIBS coop_proto
                  DEPENDS coopctl)

# QoS settings over the XML profiles (issue 9): applied to the right endpoints, mismatches loud.
coop_add_dds_test(qos_settings_dds_test dds SOURCES qos_settings_dds_test.cpp LIBS coop_dds)
# `coopctl sweep` (two short cells, the QoS the writers announce) and `coopctl latency --ping`.
coop_add_dds_test(sweep_process_test process SERIAL SOURCES sweep_process_test.cpp
                  LIBS coop_proto
                  DEPENDS coopctl coop_sim coop_controller coop_weighting coop_mission coop_uav
                          coop_ugv coop_localizer coop_record)
target_compile_definitions(sweep_process_test PRIVATE COOP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# `coopctl scale` on a 4-UGV real-time team for a few seconds: sane figures, not a speed (issue 9).
coop_add_dds_test(scale_process_test process SERIAL SOURCES scale_process_test.cpp LIBS coop_proto
                  DEPENDS coopctl coop_sim coop_controller coop_weighting coop_mission coop_uav
                          coop_ugv coop_localizer coop_record)
# The robot content filter, match counts and shared-memory unicast of core/dds (issue 9, scale).
coop_add_dds_test(dds_scale_test dds SOURCES dds_scale_test.cpp LIBS coop_dds)
