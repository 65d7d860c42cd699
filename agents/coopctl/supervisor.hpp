/// @file
/// Supervisor: starts the team's processes (one log file each), notices exits, restarts the
/// ones whose policy says so, and stops everything. Children get PR_SET_PDEATHSIG, so they
/// exit even if coopctl itself is killed with -9. No DDS.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "team_plan.hpp"

namespace coop::coopctl {

struct ExitEvent {
  std::string name;
  int code = 0;            ///< exit code, or 128 + signal
  bool restarted = false;  ///< a restart is scheduled (after the restart delay)
};

/// Something the supervisor did or saw, for the team-event log (coop/events).
struct SupervisorNote {
  std::string kind;    ///< start | exit | restart | fault
  std::string target;  ///< process name
  std::string detail;
};

/// This executable's path (/proc/self/exe), to start more of itself. Throws std::runtime_error
/// if it cannot be resolved.
std::string self_executable();

/// How spawn_child() starts a process.
struct SpawnOptions {
  std::vector<std::string> env;  ///< "NAME=value" entries added to this process's environment
  /// In a process group of its own: a terminal's Ctrl-C reaches only coopctl, which then stops
  /// its children in order.
  bool own_process_group = false;
  /// Starts with no signal blocked (coopctl's SignalStopper blocks them in its own threads, and
  /// a child would inherit the mask).
  bool clear_signal_mask = false;
  bool append_log = false;  ///< append to `log` (a restarted process) instead of truncating it
};

/// Starts argv[0] (a path) with argv, stdout and stderr into `log`; the child gets SIGTERM when
/// this process dies. Everything the child needs is built before fork(), so the child only
/// makes async-signal-safe calls until exec. Throws std::runtime_error if fork() fails.
pid_t spawn_child(const std::vector<std::string>& argv, const std::string& log,
                  const SpawnOptions& options = {});

class Supervisor {
 public:
  /// @param restart_delay how long after an unexpected exit a restart happens (a crash loop
  ///        then costs little, and peers see the absence, e.g. a controller drops the UGV).
  explicit Supervisor(std::string log_dir, int max_restarts = 5,
                      std::chrono::milliseconds restart_delay = std::chrono::milliseconds(0));
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// Starts a process; its stdout and stderr go to LOG_DIR/<name>.log (appended on restarts).
  void start(const ProcessSpec& spec);
  /// Reaps exited children; restarts those with a restart policy (up to max_restarts each).
  std::vector<ExitEvent> poll();
  /// SIGTERM to every live child, then SIGKILL after `grace`. Returns the exit codes.
  std::map<std::string, int> stop_all(std::chrono::milliseconds grace);
  /// Sends `sig` to one child by agent name; false if unknown or not running.
  bool signal(const std::string& name, int sig);
  /// Injects a fault: sends `sig` (SIGKILL, SIGTERM, SIGSTOP, SIGCONT) to one child. With
  /// `restart_after`, a killed child is restarted that long after it exits whatever its policy,
  /// and a stopped one gets SIGCONT that long after. Returns false (and does nothing) if the
  /// child is unknown or not running.
  bool inject(const std::string& name, int sig,
              std::optional<std::chrono::milliseconds> restart_after, const std::string& why);
  /// Everything started, seen exiting, restarted or injected since the last call.
  std::vector<SupervisorNote> take_notes();
  /// The pid of a running child, or -1.
  pid_t pid(const std::string& name) const;

  bool running(const std::string& name) const;
  std::size_t running_count() const;
  std::string log_path(const std::string& name) const;
  /// Why a process stopped: the last log line that says "failed" or "error", else the last
  /// non-empty line.
  std::string last_log_line(const std::string& name) const;
  int restarts(const std::string& name) const;

 private:
  struct Child {
    ProcessSpec spec;
    pid_t pid = -1;
    int restarts = 0;
    bool running = false;
    bool restart_pending = false;
    std::chrono::steady_clock::time_point restart_at{};
    std::optional<std::chrono::milliseconds> forced_restart;  ///< from an injected kill
    bool stopped = false;                                     ///< SIGSTOP'ed by a fault
    std::optional<std::chrono::steady_clock::time_point> cont_at;
  };
  /// @param restart a restart: the child gets runtime::kRejoinEnv=1 (it joins a running team).
  pid_t spawn(const ProcessSpec& spec, bool restart);
  static const char* sigabbrev(int sig);

  std::string log_dir_;
  int max_restarts_;
  std::chrono::milliseconds restart_delay_;
  std::map<std::string, Child> children_;
  std::vector<SupervisorNote> notes_;
};

}  // namespace coop::coopctl
