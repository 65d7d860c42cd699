/// @file
/// The launcher's side of a team spread over several hosts: `coopctl launch` runs the processes
/// placed on its own host itself and sends the others to their host's `coopctl host` daemon
/// (coop/host/command, one instance per host: the desired process set, faults, stop), follows
/// them on coop/host/status, and starts the discovery servers the scenario places on its host.
/// README "Several hosts".
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/stop.hpp"
#include "host_placement.hpp"
#include "supervisor.hpp"

namespace coop::coopctl {

/// `coopctl launch` options for several hosts.
struct HostLaunchOptions {
  std::string local_host;         ///< --host: the launching host's name (default: by address)
  std::string discovery_servers;  ///< --discovery-servers A:P;B:P (default: the scenario's)
  double hosts_timeout_s = 20.0;  ///< --hosts-timeout: how long to wait for the daemons
};

class HostLaunch {
 public:
  /// @param run_name the run folder's name: each daemon logs to OUT/<run_name>/logs on its host.
  HostLaunch(TeamPlacement placement, std::string bin_dir, std::string scenario_path,
             std::string run_name, double restart_delay_s, int max_restarts);
  ~HostLaunch();
  HostLaunch(const HostLaunch&) = delete;
  HostLaunch& operator=(const HostLaunch&) = delete;

  const TeamPlacement& placement() const { return placement_; }

  /// Exports $COOP_DISCOVERY_SERVERS and $COOP_INTERFACE (read by this process's participant and
  /// inherited by the local processes) and starts the discovery servers placed on this host
  /// (their logs in `log_dir`). Throws std::runtime_error if one cannot be started.
  void prepare(const std::string& log_dir);
  /// Creates the command writer and the status reader on `participant` (coop_hosts profile) and
  /// sends the remote discovery servers to their hosts.
  void connect(dds::Participant& participant);
  /// Deletes the writers and readers of connect(); call before the participant goes away.
  void disconnect();

  /// True for a process that runs on another host, or a discovery server this launch runs.
  bool manages(const std::string& name) const;
  /// True for a process of the plan placed on another host.
  bool remote(const std::string& name) const { return !placement_.is_local(name); }
  /// Adds a remote process to its host's command and publishes it. Throws std::invalid_argument
  /// if it does not fit the IDL bounds (argument length, counts).
  void start(const ProcessSpec& spec);
  /// Waits until every host with processes runs this launch and every process sent so far is
  /// running. False (with `why`: which host or process, and what it said) on timeout, refusal,
  /// a failed start, or a stop request.
  bool wait_ready(std::chrono::milliseconds timeout, runtime::StopFlag& stop, std::string* why);
  /// Exits of remote processes (from the daemons' status) and of the local discovery servers
  /// since the last call; a lost host's running processes count as exited (code -1).
  std::vector<ExitEvent> poll();
  /// Sends a fault to a remote process's host. False if it is not running there.
  bool inject(const std::string& name, int sig,
              std::optional<std::chrono::milliseconds> restart_after, const std::string& why);
  /// The last log line the host reported for a remote process (or a local server's).
  std::string last_log_line(const std::string& name) const;
  /// Restarts of a remote process so far (as its host reports them), or of a local server.
  int restarts(const std::string& name) const;
  /// Remote processes of the plan running now.
  std::size_t running_count() const;
  /// Tells every host to stop this launch's processes.
  void request_stop(std::chrono::milliseconds grace);
  /// Waits until every host reports them stopped (or is lost, or `timeout`), then stops the
  /// local discovery servers.
  void wait_stopped(std::chrono::milliseconds timeout);

 private:
  struct Remote {
    std::string host;
    std::uint32_t exits_seen = 0;
    std::uint32_t restarts = 0;
    bool running = false;
    std::string detail;
  };
  struct HostSeen {
    std::optional<HostStatus> status;
    eprosima::fastrtps::rtps::InstanceHandle_t writer;
    bool lost = false;
  };
  void publish(const std::string& host);
  void add_to_command(const std::string& host, const ProcessSpec& spec);
  void publish_event(const std::string& kind, const std::string& target, const std::string& detail);

  TeamPlacement placement_;
  std::string bin_dir_;
  std::string scenario_path_;
  std::string scenario_text_;
  std::string run_name_;
  double restart_delay_s_;
  int max_restarts_;
  std::uint64_t launch_id_;
  std::unique_ptr<Supervisor> servers_;  ///< the discovery servers on this host
  std::set<std::string> server_names_;
  std::map<std::string, HostCommand> commands_;  ///< by host
  std::map<std::string, Remote> remotes_;        ///< remote processes (and servers) by name
  std::uint32_t next_signal_ = 0;
  mutable std::mutex mutex_;
  std::map<std::string, HostSeen> seen_;  ///< by host, fed by the status reader
  std::unique_ptr<dds::Writer<HostCommand>> command_writer_;
  std::unique_ptr<dds::Writer<TeamEvent>> events_;
  std::unique_ptr<dds::Reader<HostStatus>> status_reader_;
  std::atomic<bool> quit_{false};
  std::thread heartbeat_;
};

}  // namespace coop::coopctl
