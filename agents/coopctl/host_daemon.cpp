#include "host_daemon.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/shm_reclaim.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/realtime.hpp"
#include "coop/runtime/stop.hpp"
#include "host_placement.hpp"
#include "supervisor.hpp"
#include "team_plan.hpp"

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;
using Handle = eprosima::fastrtps::rtps::InstanceHandle_t;
using Clock = std::chrono::steady_clock;

std::chrono::milliseconds ms(double seconds) {
  return std::chrono::milliseconds(static_cast<long>(std::max(0.0, seconds) * 1000.0));
}

std::string default_bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : exe.parent_path().parent_path().parent_path().string();
}

/// One process of the current launch, as reported on coop/host/status.
struct ProcessState {
  HostProcessState state = PROCESS_STARTING;
  std::uint32_t pid = 0;
  std::int32_t exit_code = 0;
  std::uint32_t exits = 0;
  bool restarted = false;
  std::string detail;
};

/// The launch this daemon serves: its command, supervisor and process states.
struct Launch {
  HostCommand command;
  Handle writer;
  std::string run_dir;
  std::string scenario_path;
  std::unique_ptr<Supervisor> sup;
  /// The discovery servers: restarted only once their clients dropped the dead instance
  /// (discovery_restart_delay_s), hence a supervisor of their own.
  std::unique_ptr<Supervisor> servers;
  std::set<std::string> server_names;
  std::vector<std::string> order;  ///< process names in start order
  std::map<std::string, ProcessState> procs;
  std::uint32_t last_signal = 0;
  bool stopped = false;

  Supervisor& of(const std::string& name) {
    return server_names.count(name) != 0 ? *servers : *sup;
  }
};

class HostDaemon {
 public:
  HostDaemon(dds::Participant& participant, std::string host, std::string address,
             std::string bin_dir, std::string out_root)
      : host_(std::move(host)),
        address_(std::move(address)),
        bin_dir_(std::move(bin_dir)),
        out_root_(std::move(out_root)),
        status_(participant, dds::topics::kHostStatus),
        events_(participant, dds::topics::kTeamEvents),
        commands_(participant, dds::topics::kHostCommand,
                  [this](const HostCommand& c, const eprosima::fastdds::dds::SampleInfo& info) {
                    if (c.host().to_string() == host_) {
                      std::lock_guard<std::mutex> lock(mutex_);
                      pending_.emplace_back(c, info.publication_handle);
                    }
                  }) {
    commands_.on_liveliness([this](const dds::LivelinessEvent& e) {
      spdlog::debug("coop/host/command: a writer is {}", e.alive ? "alive" : "not alive");
      if (!e.alive) {
        std::lock_guard<std::mutex> lock(mutex_);
        lost_writers_.push_back(e.writer);
      }
    });
    // Liveliness of the status writer from its own thread: a blocking stop (SIGTERM, grace,
    // SIGKILL) must not make the launcher believe this daemon is gone.
    heartbeat_ = std::thread([this] {
      while (!quit_.load()) {
        status_.raw()->assert_liveliness();
        std::this_thread::sleep_for(std::chrono::milliseconds(400));
      }
    });
  }

  ~HostDaemon() {
    quit_.store(true);
    heartbeat_.join();
  }

  /// One turn of the loop: new commands, lost launchers, process exits, status.
  void step() {
    std::vector<std::pair<HostCommand, Handle>> commands;
    std::vector<Handle> lost;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      commands.swap(pending_);
      lost.swap(lost_writers_);
    }
    for (auto& [c, writer] : commands) handle(c, writer);
    if (launch_ && !launch_->stopped) {
      for (const Handle& h : lost) {
        if (h == launch_->writer) {
          stop_launch("its launcher's liveliness was lost (launcher killed or unreachable)");
          break;
        }
      }
    }
    if (launch_ && !launch_->stopped && commands_.matched() == 0) {
      stop_launch("its launcher is gone (no command writer matched)");
    }
    if (launch_ && !launch_->stopped) {
      start_pending();
      auto exits = launch_->sup->poll();
      const auto server_exits = launch_->servers->poll();
      exits.insert(exits.end(), server_exits.begin(), server_exits.end());
      for (const auto& e : exits) {
        ProcessState& p = launch_->procs[e.name];
        p.exit_code = e.code;
        ++p.exits;
        p.restarted = e.restarted;
        p.state = e.restarted ? PROCESS_RESTART_PENDING : PROCESS_EXITED;
        p.detail = launch_->of(e.name).last_log_line(e.name).substr(0, 160);
        spdlog::log(e.code == 0 ? spdlog::level::info : spdlog::level::warn,
                    "{} exited with {}{}: {}", e.name, e.code,
                    e.restarted ? " (restart scheduled)" : "", p.detail);
        changed_ = true;
      }
      for (auto& [name, p] : launch_->procs) {
        if (p.state == PROCESS_RESTART_PENDING && launch_->of(name).running(name)) {
          p.state = PROCESS_RUNNING;
          p.pid = static_cast<std::uint32_t>(launch_->of(name).pid(name));
          changed_ = true;
        }
      }
      publish_notes();
    }
    const auto now = Clock::now();
    if (changed_ || now - last_status_ >= std::chrono::milliseconds(500)) {
      publish_status();
      last_status_ = now;
      changed_ = false;
    }
  }

  /// Stops the current launch's processes (daemon shutdown).
  void shutdown() {
    if (launch_ && !launch_->stopped) {
      stop_launch("coopctl host is stopping");
    }
    publish_status();
  }

 private:
  void handle(const HostCommand& c, const Handle& writer) {
    if (launch_ && c.launch_id() == launch_->command.launch_id()) {
      launch_->command = c;
      launch_->writer = writer;
      if (c.action() == HOST_STOP && !launch_->stopped) {
        stop_launch("the launch asked to stop");
      }
      if (!launch_->stopped) apply_signals();
      changed_ = true;
      return;
    }
    if (c.action() == HOST_STOP) {
      return;  // the end of a launch this daemon does not run (or no longer runs)
    }
    if (launch_ && !launch_->stopped) {
      detail_ = "busy with launch " + std::to_string(launch_->command.launch_id()) +
                "; refused launch " + std::to_string(c.launch_id());
      spdlog::error("{}", detail_);
      changed_ = true;
      return;
    }
    adopt(c, writer);
  }

  void adopt(const HostCommand& c, const Handle& writer) {
    auto l = std::make_unique<Launch>();
    l->command = c;
    l->writer = writer;
    const std::string run_name = c.run_name().to_string().empty()
                                     ? "launch-" + std::to_string(c.launch_id())
                                     : c.run_name().to_string();
    l->run_dir = fs::absolute(fs::path(out_root_) / run_name).string();
    std::error_code ec;
    fs::create_directories(fs::path(l->run_dir) / "logs", ec);
    l->scenario_path = (fs::path(l->run_dir) / "scenario.txtpb").string();
    std::ofstream(l->scenario_path) << c.scenario_text().to_string();
    if (ec) {
      detail_ = "cannot create " + l->run_dir + ": " + ec.message();
      spdlog::error("launch {}: {}", c.launch_id(), detail_);
    } else {
      detail_.clear();
    }
    const std::string logs = (fs::path(l->run_dir) / "logs").string();
    l->sup = std::make_unique<Supervisor>(logs, static_cast<int>(c.max_restarts()),
                                          ms(c.restart_delay_s()));
    l->servers = std::make_unique<Supervisor>(logs, 1000,
                                              ms(discovery_restart_delay_s(c.restart_delay_s())));
    spdlog::info("launch {} ({}): {} process(es); logs in {}/logs", c.launch_id(), run_name,
                 c.processes().size(), l->run_dir);
    launch_ = std::move(l);
    changed_ = true;
    apply_signals();
  }

  /// Starts every process of the command not started yet, in order.
  void start_pending() {
    for (const HostProcess& hp : launch_->command.processes()) {
      const std::string name = hp.name().to_string();
      if (launch_->procs.count(name) != 0) continue;
      ProcessSpec spec;
      spec.name = name;
      spec.role = hp.role().to_string();
      spec.restart = hp.restart();
      std::vector<std::string> argv;
      for (const auto& a : hp.argv()) argv.push_back(a.to_string());
      spec.argv = expand_argv(argv, bin_dir_, launch_->scenario_path, dds::default_profiles_file());
      ProcessState& p = launch_->procs[name];
      launch_->order.push_back(name);
      if (spec.role == "discovery") launch_->server_names.insert(name);
      const auto fail = [&](int code, const std::string& why) {
        p.state = PROCESS_FAILED;
        p.exit_code = code;
        p.exits = 1;
        p.detail = why.substr(0, 160);
        spdlog::error("launch {}: {}: {}", launch_->command.launch_id(), name, why);
      };
      // scheduling { }: a priority or CPUs this host will not give fail the process here, once,
      // instead of its start-up failing (and, for a restartable role, restarting) on its own.
      const std::string refusal =
          scheduling_refusal(spec.argv, runtime::can_set_fifo_priority, runtime::can_use_cpus);
      if (!refusal.empty()) {
        fail(1, "not started: " + refusal);
      } else {
        try {
          launch_->of(name).start(spec);
          p.state = PROCESS_RUNNING;
          p.pid = static_cast<std::uint32_t>(launch_->of(name).pid(name));
        } catch (const std::exception& e) {
          fail(127, e.what());
        }
      }
      changed_ = true;
    }
  }

  void apply_signals() {
    for (const HostSignal& s : launch_->command.signals()) {
      if (s.id() <= launch_->last_signal) continue;
      launch_->last_signal = s.id();
      const std::optional<std::chrono::milliseconds> after =
          s.restart_after_s() >= 0.0 ? std::optional(ms(s.restart_after_s())) : std::nullopt;
      const std::string target = s.process().to_string();
      if (!launch_->of(target).inject(target, s.signal(), after, s.why().to_string())) {
        publish_event("note", s.process().to_string(),
                      s.why().to_string() + " fault skipped: the process is not running");
      }
    }
    publish_notes();
  }

  void stop_launch(const std::string& why) {
    spdlog::info("launch {}: stopping, {}", launch_->command.launch_id(), why);
    detail_ = "stopped: " + why;
    publish_status(HOST_STOPPING);
    const auto grace = ms(launch_->command.grace_s() > 0.0 ? launch_->command.grace_s() : 3.0);
    auto codes = launch_->sup->stop_all(grace);
    codes.merge(launch_->servers->stop_all(grace));
    for (const auto& [name, code] : codes) {
      ProcessState& p = launch_->procs[name];
      p.state = PROCESS_EXITED;
      p.exit_code = code;
      ++p.exits;
      p.restarted = false;
    }
    for (auto& [name, p] : launch_->procs) {
      if (p.state == PROCESS_RESTART_PENDING) p.state = PROCESS_EXITED;
    }
    publish_notes();
    launch_->stopped = true;
    // Dead owners' segments and ports, unless another team (or any Fast DDS process) still runs
    // here: it may queue descriptors of a segment that was just killed (shm_reclaim.hpp).
    std::string kept;
    if (!coop::dds::clean_dead_shm_when_alone(&kept)) {
      spdlog::info("shared memory left as it is: {}", kept);
    }
    changed_ = true;
  }

  void publish_notes() {
    for (Supervisor* sup : {launch_->sup.get(), launch_->servers.get()}) {
      for (const auto& n : sup->take_notes()) {
        publish_event(n.kind, n.target, n.detail + " on host " + host_);
      }
    }
  }

  void publish_event(const std::string& kind, const std::string& target,
                     const std::string& detail) {
    TeamEvent e;
    e.kind(kind.substr(0, 16));
    e.target(target.substr(0, 32));
    e.detail(detail.substr(0, 160));
    events_.write(e);
  }

  void publish_status(std::optional<HostState> forced = std::nullopt) {
    HostStatus s;
    s.host(host_);
    s.address(address_.substr(0, 16));
    s.detail(detail_.substr(0, 160));
    if (launch_) {
      s.state(forced ? *forced : launch_->stopped ? HOST_IDLE : HOST_RUNNING);
      s.launch_id(launch_->command.launch_id());
      s.run_dir(launch_->run_dir.substr(0, 256));
      for (const auto& name : launch_->order) {
        const ProcessState& p = launch_->procs[name];
        HostProcessStatus ps;
        ps.name(name);
        ps.state(p.state);
        ps.pid(p.state == PROCESS_RUNNING ? p.pid : 0);
        ps.exit_code(p.exit_code);
        ps.exits(p.exits);
        ps.restarted(p.restarted);
        ps.restarts(static_cast<std::uint32_t>(launch_->of(name).restarts(name)));
        ps.detail(p.detail.substr(0, 160));
        s.processes().push_back(ps);
      }
    } else {
      s.state(HOST_IDLE);
    }
    status_.write(s);
  }

  std::string host_;
  std::string address_;
  std::string bin_dir_;
  std::string out_root_;
  dds::Writer<HostStatus> status_;
  dds::Writer<TeamEvent> events_;
  std::mutex mutex_;
  std::vector<std::pair<HostCommand, Handle>> pending_;
  std::vector<Handle> lost_writers_;
  dds::Reader<HostCommand> commands_;  // after what its callbacks use
  std::unique_ptr<Launch> launch_;
  std::string detail_;
  bool changed_ = true;
  Clock::time_point last_status_{};
  std::atomic<bool> quit_{false};
  std::thread heartbeat_;
};

}  // namespace

int host_command(int argc, char** argv) {
  std::string name;
  int domain = 0;
  std::string profile = dds::kHostsProfile;
  std::string interface_address;
  std::string servers;
  std::string bin_dir = default_bin_dir();
  std::string out = "runs";
  std::string log_level = "info";
  runtime::OptionParser parser("coopctl host --name H");
  parser.add("name", "this host's name in the scenario's hosts (required)", &name);
  parser.add("domain", "DDS domain of the launches it serves", &domain);
  parser.add("interface", "this host's IPv4 address (default $COOP_INTERFACE)", &interface_address);
  parser.add("discovery-servers", "A:P;B:P (default $COOP_DISCOVERY_SERVERS)", &servers);
  parser.add("profile", "participant profile (default coop_hosts)", &profile);
  parser.add("bin-dir", "build tree with the executables", &bin_dir);
  parser.add("out", "run folders go to OUT/<run>/ (logs in OUT/<run>/logs)", &out);
  parser.add("log-level", "trace, debug, info, warn, error", &log_level);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl host")) {
    return *rc;
  }
  const auto from_env = [](std::string& value, const char* env) {
    if (value.empty()) {
      const char* v = std::getenv(env);
      value = v != nullptr ? v : "";
    }
  };
  from_env(interface_address, dds::kInterfaceEnv);
  from_env(servers, dds::kDiscoveryServersEnv);
  if (name.empty() || !parser.positional().empty()) {
    std::fprintf(stderr, "coopctl host: error: --name H expected (and no positional argument)\n");
    return 2;
  }
  if (!dds::is_ipv4_unicast(interface_address)) {
    std::fprintf(stderr, "coopctl host: error: --interface: '%s' is not an IPv4 address\n",
                 interface_address.c_str());
    return 2;
  }
  try {
    dds::parse_discovery_servers(servers);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl host: error: --discovery-servers: %s\n", e.what());
    return 2;
  }
  runtime::setup_logging("coopctl host " + name, spdlog::level::from_str(log_level));
  // The participant and every process this daemon starts read these (coop_hosts profile).
  ::setenv(dds::kInterfaceEnv, interface_address.c_str(), 1);
  ::setenv(dds::kDiscoveryServersEnv, servers.c_str(), 1);
  ::setenv(dds::kHostEnv, name.c_str(), 1);  // who they are, in the others' QoS MISMATCH lines
  dds::route_fastdds_log_to_spdlog();
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  try {
    dds::Participant participant(dds::ParticipantOptions{domain, profile, "", "host_" + name});
    HostDaemon daemon(participant, name, interface_address, bin_dir, out);
    spdlog::info("host '{}' at {} on domain {}: discovery servers {}, executables from {}", name,
                 interface_address, domain, servers, bin_dir);
    while (!stop.requested()) {
      daemon.step();
      stop.wait_until(Clock::now() + std::chrono::milliseconds(50));
    }
    daemon.shutdown();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl host: start-up failed: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace coop::coopctl
