/// @file
/// The agent runner: every coop process gets the same options, logging, signal handling,
/// participant, status/liveliness publication and fixed-rate loop from here.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "coop/dds/match_watch.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"

namespace coop::dds {

/// Options every process accepts.
struct CommonOptions {
  int domain = 0;
  std::string profile;        ///< participant profile (default: $COOP_PROFILE or coop_local)
  std::string profiles_file;  ///< XML profiles (default: $COOP_PROFILES_FILE or the shipped one)
  std::string log_level = "info";
  std::string name;  ///< agent name (default: the role, or what the agent chooses)
  double status_rate_hz = 2.0;
  bool exit_with_parent = false;
  std::string time_mode = "realtime";  ///< realtime | lockstep (see step_driver.hpp)
  std::string lockstep_after;          ///< comma-separated agents whose tick output we consume
  double lockstep_timeout_s = 2.0;     ///< longest wait for one tick's inputs
  /// Endpoint QoS settings over the XML profiles (coop/runtime/qos_settings.hpp text form);
  /// default $COOP_QOS. Its transport chooses the participant profile when --profile is not given.
  std::string qos;
  /// > 0: SCHED_FIFO at this priority for every thread (set before DDS starts); 0: normal.
  int rt_priority = 0;
  /// Not empty: the CPUs (list form, "1" or "0,2-3") every thread may run on, set before DDS
  /// starts; empty: the affinity the process was started with.
  std::string cpus;
  /// AgentRunner::set_teardown_limit (not a command-line option).
  double teardown_limit_s = 30.0;
};

/// Handed to an agent's body: identity, participant, stop flag, status reporting and the loop.
class AgentContext {
 public:
  AgentContext(std::string name, std::string role, Participant& participant,
               runtime::StopFlag& stop, const CommonOptions& options);
  ~AgentContext();
  AgentContext(const AgentContext&) = delete;
  AgentContext& operator=(const AgentContext&) = delete;

  const std::string& name() const { return name_; }
  const std::string& role() const { return role_; }
  Participant& participant() { return participant_; }
  runtime::StopFlag& stop_flag() { return stop_; }
  bool stop_requested() const { return stop_.requested(); }
  /// The common options this process was started with (time mode, lockstep peers, ...).
  const CommonOptions& options() const { return options_; }
  bool lockstep() const { return options_.time_mode == "lockstep"; }

  /// Calls `fn` at `rate_hz` until a stop is requested; overruns appear in the status.
  /// (`max_catch_up_s`: see runtime::RateLoop; 0 restarts the schedule after any overrun.)
  void run_loop(double rate_hz, const std::function<void()>& fn, double max_catch_up_s = 0.0);
  /// From inside run_loop's `fn` (its thread): leave out the loop's next `ticks` ticks
  /// (runtime::RateLoop::skip). They still count in the loop rate of coop/status.
  void skip_loop_ticks(std::uint32_t ticks) { skip_ticks_ = ticks; }

  /// Sets the state shown on coop/status; a change is logged once (warn if not running).
  void set_state(AgentState state, const std::string& detail = {});
  void set_detail(const std::string& detail);
  void set_robot_id(std::uint32_t id) { robot_id_.store(id); }
  void count_rejected(std::uint64_t n = 1) { rejected_ += n; }
  void count_stale(std::uint64_t n = 1) { stale_ += n; }
  std::uint64_t rejected() const { return rejected_.load(); }
  std::uint64_t stale() const { return stale_.load(); }
  /// Sim time stamped on status samples (agents on the sim clock update it).
  void set_sim_time(double t) { sim_time_s_.store(t); }
  /// True once the agent reported AGENT_RUNNING (failures before that are start-up failures).
  bool ever_running() const { return ever_running_.load(); }
  /// Publishes a status sample now (the periodic publisher then skips its next beat).
  void publish_status();

 private:
  void status_thread();

  std::string name_;
  std::string role_;
  Participant& participant_;
  runtime::StopFlag& stop_;
  CommonOptions options_;
  double status_period_s_;
  Writer<AgentStatus> status_writer_;
  std::mutex status_mutex_;
  AgentState state_ = AGENT_STARTING;
  std::string detail_;
  std::atomic<bool> ever_running_{false};
  std::atomic<std::uint32_t> robot_id_{0};
  std::atomic<std::uint64_t> rejected_{0};
  std::atomic<std::uint64_t> stale_{0};
  std::uint32_t skip_ticks_ = 0;  // run_loop's thread only
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> catch_ups_{0};
  std::atomic<double> loop_rate_hz_{0.0};
  std::atomic<double> sim_time_s_{0.0};
  std::atomic<std::int64_t> last_publish_ns_{0};
  std::int64_t start_ns_;
  MatchCounts matches_;            ///< counted by the status thread (status_mutex_)
  MatchCounts published_matches_;  ///< in the last status sample (status_mutex_)
  runtime::StopFlag status_stop_;
  std::thread thread_;
};

/// The teardown limit: arm_teardown_alarm(limit_s) starts a timer of the process (setitimer,
/// SIGALRM; no thread of its own) at whose end the process writes "still not ended ... after the
/// stop" to stderr and exits at once with the code set by set_teardown_exit_code (default 0),
/// unless disarm_teardown_alarm() came first. Arming again restarts it; limit_s <= 0 does nothing.
/// AgentRunner arms it when its agent's stop is seen (by the status thread) and again when the
/// body returned, and disarms it before run() returns.
void arm_teardown_alarm(double limit_s);
void disarm_teardown_alarm();
void set_teardown_exit_code(int code);

/// Parses the common options, sets up logging and signals, creates the participant and runs
/// the agent's body. Exit codes: 0 clean stop, 1 start-up or run-time failure (one line on
/// stderr saying why), 2 bad command line.
class AgentRunner {
 public:
  AgentRunner(std::string program, std::string role, std::string summary);

  /// Agents register their own options here before run().
  runtime::OptionParser& options() { return parser_; }
  CommonOptions& common() { return common_; }
  /// The agent name used when --name is not given.
  void set_default_name(std::string name) { default_name_ = std::move(name); }

  int run(int argc, char** argv, const std::function<int(AgentContext&)>& body);

  /// How long the process may take to end once a stop is requested (signal, the body's own
  /// request, a stuck transport) before it exits anyway: a process that stopped itself (the
  /// simulator at its duration) and then hangs in teardown (Fast DDS deleting its entities) would
  /// otherwise keep its launcher waiting for good. The exit is reported on stderr and keeps the
  /// exit code the stop implies (0; 1 after a stuck transport). Default 30 s; 0: never. Counted
  /// from when the status thread sees the stop (every status period) or the body returned.
  void set_teardown_limit(double seconds) { common_.teardown_limit_s = seconds; }

 private:
  std::string program_;
  std::string role_;
  std::string default_name_;
  CommonOptions common_;
  runtime::OptionParser parser_;
};

}  // namespace coop::dds
