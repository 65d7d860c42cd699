/// @file
/// The DDS-free parts of `coopctl scale` (issue 9, item 5): reading a process's CPU time, PSS and
/// threads from /proc, the expected number of matches of every participant computed from the
/// endpoints seen by builtin discovery (with the DDS request/offered QoS rules), the team's
/// discovery time from the agents' reported match counts, the nominal rate of each stream, the
/// N-UGV scenario generator, and the table and JSON of the figures.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coop/runtime/qos_match.hpp"
#include "scenario.pb.h"

namespace coop::coopctl::scale {

// --------------------------------------------------------------------------------------- /proc

/// The fields of /proc/PID/stat that the tool uses.
struct ProcStat {
  pid_t pid = 0;
  pid_t ppid = 0;
  std::string comm;               ///< the executable name (without the parentheses)
  std::uint64_t utime_ticks = 0;  ///< user CPU time, clock ticks (sysconf(_SC_CLK_TCK))
  std::uint64_t stime_ticks = 0;  ///< system CPU time, clock ticks
  long threads = 0;               ///< num_threads
  std::uint64_t start_ticks = 0;  ///< start time, clock ticks after boot
};
/// Parses the text of /proc/PID/stat (comm may hold spaces and parentheses); nullopt if it is
/// not one.
std::optional<ProcStat> parse_proc_stat(std::string_view text);

/// Proportional and resident set sizes in kB from /proc/PID/smaps_rollup (-1 when absent).
struct ProcMemory {
  double pss_kb = -1.0;
  double rss_kb = -1.0;
};
ProcMemory parse_smaps_rollup(std::string_view text);

/// The agent name of a coop process from its command line: the value of --name, else the
/// executable's base name.
std::string agent_name(const std::vector<std::string>& argv);

/// Every descendant of `root` (children, their children, ...), given (pid, ppid) pairs; sorted.
std::vector<pid_t> descendants(pid_t root, const std::vector<std::pair<pid_t, pid_t>>& pid_ppid);

/// Readers of the live /proc (nullopt / -1 / empty when the process is gone).
std::optional<ProcStat> read_proc_stat(pid_t pid);
ProcMemory read_proc_memory(pid_t pid);
/// Entries of /proc/PID/task; -1 if the process is gone.
int count_threads(pid_t pid);
/// The names of the threads (/proc/PID/task/*/comm), in task-id order.
std::vector<std::string> thread_names(pid_t pid);
std::vector<std::string> read_cmdline(pid_t pid);
/// (pid, ppid) of every process on the machine.
std::vector<std::pair<pid_t, pid_t>> list_processes();

// ---------------------------------------------------------------------------------- discovery

/// The QoS of an endpoint that decides whether a writer and a reader match, and the rule
/// (coop/runtime/qos_match.hpp, shared with the agents' QoS MISMATCH reports).
using runtime::compatible;
using runtime::EndpointQos;

/// One DataWriter or DataReader of the domain.
struct Endpoint {
  std::string guid;         ///< unique id of the endpoint
  std::string participant;  ///< id of its participant (the GUID prefix)
  std::string topic;
  std::string type;
  bool writer = false;
  EndpointQos qos;
};

/// For every participant: the matches its endpoints should have, i.e. for each of its writers
/// the readers of the domain on the same topic and type with a compatible QoS, plus for each of
/// its readers the writers likewise (a participant's own endpoints match each other too).
struct ExpectedMatches {
  std::uint32_t writers = 0;          ///< DataWriters of the participant
  std::uint32_t readers = 0;          ///< DataReaders
  std::uint32_t matched_readers = 0;  ///< sum over its writers
  std::uint32_t matched_writers = 0;  ///< sum over its readers
  /// Same-topic pairs left unmatched by a QoS incompatibility (both directions).
  std::uint32_t incompatible = 0;
};
std::map<std::string, ExpectedMatches> expected_matches(const std::vector<Endpoint>& endpoints);

/// One coop/status sample: the match counts an agent reported, and when.
struct StatusSample {
  std::string agent;
  std::int64_t wall_ns = 0;  ///< header.wall_time_ns at the agent
  std::uint32_t writers = 0;
  std::uint32_t readers = 0;
  std::uint32_t matched_readers = 0;
  std::uint32_t matched_writers = 0;
};

/// When each agent was fully matched, and the team's discovery time.
struct AgentDiscovery {
  std::string agent;
  bool reported = false;  ///< any status sample seen
  bool complete = false;  ///< its last sample equals the expectation
  /// The first sample from which the agent's counts equal the expectation and stay equal.
  std::int64_t complete_ns = 0;
  double complete_s = 0.0;  ///< complete_ns - start_ns
  ExpectedMatches expected;
  StatusSample last;  ///< the last sample received
};
struct DiscoveryFigures {
  /// Every agent reported and its last report equals its expectation.
  bool complete = false;
  /// Launch start to the last agent's first complete report (the team's discovery time), s.
  double time_s = 0.0;
  std::string last_agent;  ///< the agent that completed last
  std::vector<AgentDiscovery> agents;
};
/// `expected` maps an agent name to its expectation (agents without one are left out);
/// `samples` in any order; `start_ns` = the wall time at which the launch began.
DiscoveryFigures discovery(const std::map<std::string, ExpectedMatches>& expected,
                           std::vector<StatusSample> samples, std::int64_t start_ns);

// ------------------------------------------------------------------------------------- streams

/// The rate at which each periodic topic of the table is published per stream (per robot for
/// keyed topics) by a team running scenario `s` in real time: the simulator's sensor rates
/// (scenario rates or the simulator's defaults), the agents' loop rates, and for the
/// controller's outputs the estimate rate (= camera rate). nullopt for an aperiodic topic or one
/// the team does not publish in this kinematics mode (sim/*_velocity with full dynamics, rotor
/// and wheel speeds with ideal kinematics, step_done in real time).
std::optional<double> nominal_rate_hz(const std::string& topic, const scenario::Scenario& s);

// ------------------------------------------------------------------------------------ scenario

/// The base scenario with `n` UGVs placed by `coopctl sweep`'s team-size rule
/// (sweep::set_team_size: evenly on a circle, spacing kept, formation and UAV height scaled),
/// renamed "<name>_n<n>", in real time, without its fault schedule or campaign. Throws
/// std::invalid_argument for n outside 1..64.
scenario::Scenario scale_scenario(const scenario::Scenario& base, int n);

// ------------------------------------------------------------------------------------- figures

struct ProcessFigures {
  std::string name;  ///< agent name (--name), or the executable for coopctl
  std::string role;  ///< the agent role (coop/status), "launcher" for coopctl
  pid_t pid = 0;
  bool read = false;  ///< /proc figures read at the end of the window
  double pss_mb = 0.0;
  double rss_mb = 0.0;
  int threads = 0;
  double cpu_s = 0.0;  ///< CPU time (user + system) during the steady window
  /// Process start after coopctl launch's (forked at the launch start), s; 10 ms resolution.
  double start_s = 0.0;
};

struct RoleFigures {
  std::string role;
  int processes = 0;
  double pss_mb_mean = 0.0;
  double pss_mb_max = 0.0;
  int threads_min = 0;
  int threads_max = 0;
  double cpu_pct_mean = 0.0;  ///< per process, % of one core
};

struct StreamCheck {
  std::string topic;
  double nominal_hz = 0.0;    ///< per stream
  std::uint64_t streams = 0;  ///< (sender, key) pairs seen
  std::uint64_t expected_streams = 0;
  double min_rate_hz = 0.0;  ///< the slowest stream
  double mean_rate_hz = 0.0;
  std::uint64_t samples = 0;
  std::uint64_t lost = 0;  ///< sequence gaps, summed over the writers
  bool holds = false;      ///< every stream at >= 90 % of nominal, every stream present
};

/// The figures of one team size.
struct ScaleRun {
  int ugvs = 0;
  std::string discovery_mode = "simple";
  std::string scenario;  ///< the generated scenario file
  std::string run_dir;
  int processes = 0;        ///< processes measured (team + recorder + coopctl)
  int expected_agents = 0;  ///< agents of the plan
  int agents_found = 0;     ///< agents that published a status
  DiscoveryFigures discovery;
  /// The last process of the team started this long after the launch start, s; the discovery
  /// time minus it is the matching alone (start-up of the processes left out).
  double last_start_s = 0.0;
  std::vector<ProcessFigures> process_figures;
  std::vector<RoleFigures> roles;
  double window_s = 0.0;      ///< steady window over which CPU, rates and losses are measured
  double cpu_team_pct = 0.0;  ///< agents + simulator, % of all cores
  double cpu_all_pct = 0.0;   ///< plus the recorder and coopctl launch
  int cores = 0;
  double load_before = 0.0;  ///< 1-minute load average before the run
  double load_after = 0.0;
  std::vector<StreamCheck> streams;
  bool rates_hold = false;  ///< every periodic stream holds its rate
  std::uint64_t lost = 0;   ///< on every stream, in the steady window
  /// The same over the whole recording: start-up (discovery) and stop included.
  std::uint64_t lost_whole_run = 0;
  /// Camera sample -> first wheel (or sim/ugv_velocity) command derived from it, recorder's
  /// receive time (us); count 0 if none.
  double chain_p50_us = 0.0;
  double chain_p99_us = 0.0;
  std::uint64_t chain_samples = 0;
  std::string chain_topic;
  /// The same chain received by coopctl scale's own reader of that topic during the steady
  /// window (a consumer as light as the simulator's reader; the recorder is a busy one).
  double tap_chain_p50_us = 0.0;
  double tap_chain_p99_us = 0.0;
  std::uint64_t tap_chain_samples = 0;
  /// The same chain where it ends, the simulator receiving the command (its log line, the whole
  /// run; parse_sim_chain): the definition, and free of the observers' scheduling.
  double sim_chain_p50_us = 0.0;
  double sim_chain_p99_us = 0.0;
  std::uint64_t sim_chain_samples = 0;
  std::vector<std::string> notes;
};

/// The chain figures of coop_sim's "chain camera -> UGV command received by the simulator"
/// log line in `log_text` (the last one): count, p50, p99. False when there is none.
bool parse_sim_chain(const std::string& log_text, std::uint64_t& samples, double& p50_us,
                     double& p99_us);

/// Per-role summary of the process figures (roles in first-seen order).
std::vector<RoleFigures> summarize_roles(const std::vector<ProcessFigures>& processes,
                                         double window_s);
/// Judges the per-topic figures against the nominal rates; `expected_streams` per topic.
StreamCheck check_stream(const std::string& topic, double nominal_hz,
                         std::uint64_t expected_streams, const std::vector<double>& stream_rates_hz,
                         std::uint64_t samples, std::uint64_t lost);

/// Terminal table: one row per team size (discovery, memory, CPU, rates, losses), then per role.
std::string format_table(const std::vector<ScaleRun>& runs);
/// The same figures as JSON (keys documented in agents/coopctl/README.md).
std::string to_json(const std::vector<ScaleRun>& runs, const std::string& machine);

/// Parses "4,10,30" into sizes in 1..64; throws std::invalid_argument naming the bad item.
std::vector<int> parse_sizes(const std::string& text);

}  // namespace coop::coopctl::scale
