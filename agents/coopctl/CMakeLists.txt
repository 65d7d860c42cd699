# coopctl: launch, supervise, inspect. The plan and the supervisor are DDS-free libraries.
add_library(coop_coopctl_core STATIC team_plan.cpp supervisor.cpp faults.cpp)
target_include_directories(coop_coopctl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_core PUBLIC coop_scenario)
coop_project_target(coop_coopctl_core)

add_library(coop_coopctl_report STATIC report.cpp compare.cpp campaign.cpp)
target_include_directories(coop_coopctl_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_report PUBLIC coop_mcap coop_idl coop_proto)
coop_project_target(coop_coopctl_report)

# The statistics behind `coopctl topic hz` (DDS-free, unit-tested).
add_library(coop_coopctl_rate STATIC rate_meter.cpp)
target_include_directories(coop_coopctl_rate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
coop_project_target(coop_coopctl_rate)

add_executable(coopctl main.cpp topic_tools.cpp mission_cmd.cpp kill_cmd.cpp)
target_link_libraries(coopctl PRIVATE coop_coopctl_core coop_coopctl_report coop_coopctl_rate
                                      coop_mission_io coop_dds coop_idl coop_mcap coop_runtime)
coop_project_target(coopctl)

# `coopctl latency` and `coopctl bench` (issue 9): the statistics (percentiles, sequence gaps,
# jitter, ddsperf parsing, the tables and JSON) are DDS-free and unit-tested; the MCAP, live and
# ping-pong parts are linked into coopctl.
# `coopctl topic info`'s graph of discovered endpoints: DDS-free, unit-tested.
add_library(coop_coopctl_graph STATIC topic_graph.cpp)
target_include_directories(coop_coopctl_graph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_graph PUBLIC coop_runtime)
coop_project_target(coop_coopctl_graph)
target_link_libraries(coopctl PRIVATE coop_coopctl_graph)

add_library(coop_coopctl_latency_stats STATIC latency_stats.cpp bench_stats.cpp)
target_include_directories(coop_coopctl_latency_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
coop_project_target(coop_coopctl_latency_stats)
target_sources(coopctl PRIVATE latency.cpp bench.cpp)
target_link_libraries(coopctl PRIVATE coop_coopctl_latency_stats coop_mcap coop_dds)

# `coopctl sweep` (issue 9): grid parsing, cells, scenario generation, CSV, table and plots are
# DDS-free and unit-tested; running the cells and the QoS probe are linked into coopctl.
add_library(coop_coopctl_sweep STATIC sweep.cpp)
target_include_directories(coop_coopctl_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_sweep PUBLIC coop_scenario coop_coopctl_latency_stats coop_proto)
coop_project_target(coop_coopctl_sweep)
target_sources(coopctl PRIVATE sweep_cmd.cpp ping.cpp)
# Unity batches: bench.cpp, ping.cpp and sweep_cmd.cpp have file-local helpers of the same names
# (kPongName, spawn; self_executable and find_in_path are shared now).
set_source_files_properties(bench.cpp ping.cpp sweep_cmd.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(coopctl PRIVATE coop_coopctl_sweep)

# One team over several hosts (issue 9): placement and command-line portability are DDS-free and
# unit-tested; `coopctl host` (the per-machine daemon) and the launcher's side are in coopctl.
add_library(coop_coopctl_hosts STATIC host_placement.cpp)
target_include_directories(coop_coopctl_hosts PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_hosts PUBLIC coop_scenario)
coop_project_target(coop_coopctl_hosts)
target_sources(coopctl PRIVATE host_daemon.cpp host_launch.cpp)
target_link_libraries(coopctl PRIVATE coop_coopctl_hosts)

# `coopctl scale` (issue 9): /proc figures, expected matches from discovery, discovery time,
# nominal rates, the N-UGV scenario, the table and JSON are DDS-free and unit-tested; launching
# the teams and watching discovery are linked into coopctl.
add_library(coop_coopctl_scale STATIC scale_stats.cpp)
target_include_directories(coop_coopctl_scale PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coop_coopctl_scale PUBLIC coop_scenario coop_coopctl_sweep coop_proto coop_runtime)
coop_project_target(coop_coopctl_scale)
target_sources(coopctl PRIVATE scale.cpp local_discovery_server.cpp discovery_probe.cpp)
set_source_files_properties(
  scale.cpp PROPERTIES COMPILE_DEFINITIONS
                       COOP_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/launch_scripts/scenarios")
target_link_libraries(coopctl PRIVATE coop_coopctl_scale)
