/// @file
/// The process layout of a team scenario: which executables run, with which arguments, in
/// which time mode, and with which restart policy. Pure: tests check plans without spawning.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "coop/scenario/scenario.hpp"

namespace coop::coopctl {

struct LaunchOptions {
  std::string bin_dir;        ///< build tree holding agents/*/coop_* and sim/app/coop_sim
  std::string scenario_path;  ///< passed to the processes that read it
  std::string time_mode;      ///< realtime | lockstep (empty = the scenario's)
  double duration_s = -1.0;   ///< < 0 = the scenario's
  int domain = 0;
  std::string profile;  ///< participant profile (empty = the scenario's, else default)
  std::string log_level = "info";
  std::string recording_path;  ///< MCAP file for coop_record; empty = no recorder
};

struct ProcessSpec {
  std::string name;  ///< agent name on the bus (unique)
  std::string role;  ///< sim, uav, ugv, localizer, weighting, controller, mission
  std::vector<std::string> argv;
  bool restart = false;  ///< restart when it exits unexpectedly
};

/// Time mode after applying the override ("realtime" or "lockstep").
std::string effective_time_mode(const scenario::Scenario& s, const LaunchOptions& o);

/// The participant profile of every process (and coopctl's): --profile, else the scenario's
/// qos.transport or qos_profile ("" = the default). Throws std::invalid_argument when --profile
/// contradicts qos.transport.
std::string team_profile(const scenario::Scenario& s, const LaunchOptions& o);

/// The scenario's qos { } as the agents' --qos text ("" = the XML profiles unchanged).
std::string team_qos(const scenario::Scenario& s);

/// For each process of `plan`, in order, the index of the first of `globs` (fnmatch patterns)
/// that matches its name, or -1. Throws std::invalid_argument, "FIELD[i]: 'GLOB' matches no
/// process of the team (processes: ...)", for a glob that matches no process: a typo would
/// otherwise go unnoticed. The scenario's placement { } and scheduling { } entries use it.
std::vector<int> first_matches(const std::vector<ProcessSpec>& plan,
                               const std::vector<std::string>& globs, const std::string& field);

/// Why this machine would refuse the SCHED_FIFO priority that `argv` asks with --rt-priority
/// (the planned command line of a process): "" when it asks none or `can_set` allows it, else
/// "--rt-priority N, which this user may not set here: <can_set's reason>". `can_set` is
/// runtime::can_set_fifo_priority where the process will run (a parameter, so that the plan
/// stays free of the runtime library and tests can stand in for the kernel). coopctl launch
/// checks its local processes with it before starting anything; coopctl host checks each
/// process it is told to start, and reports a refused one as failed instead of starting it.
std::string rt_priority_refusal(const std::vector<std::string>& argv,
                                const std::function<std::string(int)>& can_set);

/// Why this machine would refuse the CPUs that `argv` asks with --cpus: "" when it asks none or
/// `can_use` (runtime::can_use_cpus where the process will run) allows them, else "--cpus LIST,
/// which this process may not use here: <can_use's reason>". The kernel would start the process
/// on the CPUs it has and silently drop the others.
std::string cpus_refusal(const std::vector<std::string>& argv,
                         const std::function<std::string(const std::string&)>& can_use);

/// The first of rt_priority_refusal() and cpus_refusal(), or "": what coopctl launch and coopctl
/// host check before they start a process.
std::string scheduling_refusal(const std::vector<std::string>& argv,
                               const std::function<std::string(int)>& can_set_priority,
                               const std::function<std::string(const std::string&)>& can_use);

/// Builds the process list (every process gets --qos team_qos(s) when it is not empty). Throws
/// std::invalid_argument for an unusable scenario (no UGVs, unknown controller kind, duplicate
/// controller names, best-effort streams in lockstep).
std::vector<ProcessSpec> plan_team(const scenario::Scenario& s, const LaunchOptions& o);

}  // namespace coop::coopctl
