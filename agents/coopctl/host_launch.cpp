#include "host_launch.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>

#include "coop/runtime/clock.hpp"

namespace coop::coopctl {
namespace {

using Clock = std::chrono::steady_clock;

void check_fits(const std::string& what, std::size_t size, std::size_t max) {
  if (size > max) {
    throw std::invalid_argument(what + " is too long for coop/host/command (" +
                                std::to_string(size) + " > " + std::to_string(max) + ")");
  }
}

// A discovery server restarted within its clients' view of its lease (3 s) keeps its GUID, so the
// clients that knew the old one never announce themselves to the new one (FASTDDS-NOTES). The
// daemons outlive launches; a launch that starts its servers right after the previous one stopped
// them would therefore never hear from them. Launches on this machine with the same servers
// share a stamp file that is touched while their servers run and once more when they stop; a new
// launch waits until the stamp is a lease plus a second old.
std::string server_stamp_path(const std::string& servers) {
  return "/tmp/coop-discovery-" + std::to_string(std::hash<std::string>{}(servers)) + ".alive";
}

void touch(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return;  // /tmp not writable: the wait below is skipped, nothing else depends on it
  ::futimens(fd, nullptr);
  ::close(fd);
}

void wait_for_old_servers_to_expire(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;
  const double age_s = static_cast<double>(runtime::wall_time_ns()) * 1e-9 -
                       (static_cast<double>(st.st_mtim.tv_sec) + st.st_mtim.tv_nsec * 1e-9);
  const double need_s = kDiscoveryServerLeaseS + 1.0;
  if (age_s < 0.0 || age_s >= need_s) return;
  spdlog::info(
      "the previous launch's discovery servers stopped {:.1f} s ago: waiting {:.1f} s more so "
      "that the host daemons' clients notice and announce themselves to the new ones",
      age_s, need_s - age_s);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>((need_s - age_s) * 1e3)));
}

}  // namespace

HostLaunch::HostLaunch(TeamPlacement placement, std::string bin_dir, std::string scenario_path,
                       std::string run_name, double restart_delay_s, int max_restarts)
    : placement_(std::move(placement)),
      bin_dir_(std::move(bin_dir)),
      scenario_path_(std::move(scenario_path)),
      run_name_(std::move(run_name)),
      restart_delay_s_(restart_delay_s),
      max_restarts_(max_restarts),
      launch_id_((static_cast<std::uint64_t>(runtime::wall_time_ns()) & 0xFFFFFFFFFFFFull) |
                 (static_cast<std::uint64_t>(::getpid() & 0xFFFF) << 48)) {
  std::ifstream in(scenario_path_);
  std::stringstream text;
  text << in.rdbuf();
  scenario_text_ = text.str();
  check_fits("the scenario file " + scenario_path_, scenario_text_.size(), 32767);
  check_fits("the run folder name " + run_name_, run_name_.size(), 64);
}

HostLaunch::~HostLaunch() {
  disconnect();
  if (servers_) servers_->stop_all(std::chrono::milliseconds(2000));
  if (placement_.start_servers) touch(server_stamp_path(format_servers(placement_.servers)));
}

void HostLaunch::disconnect() {
  quit_.store(true);
  if (heartbeat_.joinable()) heartbeat_.join();
  status_reader_.reset();
  command_writer_.reset();
  events_.reset();
}

void HostLaunch::prepare(const std::string& log_dir) {
  ::setenv(dds::kDiscoveryServersEnv, format_servers(placement_.servers).c_str(), 1);
  ::setenv(dds::kInterfaceEnv, placement_.local_address.c_str(), 1);
  const auto delay = std::chrono::milliseconds(
      static_cast<long>(discovery_restart_delay_s(restart_delay_s_) * 1000.0));
  // A discovery server is infrastructure: restarted as often as it dies, while the launch runs.
  servers_ = std::make_unique<Supervisor>(log_dir, 1000, delay);
  if (!placement_.start_servers) return;
  wait_for_old_servers_to_expire(server_stamp_path(format_servers(placement_.servers)));
  for (const auto& server : placement_.servers) {
    if (server.host != placement_.local_host) continue;
    ProcessSpec spec = discovery_server_process(server);
    spec.argv = expand_argv(spec.argv, bin_dir_, scenario_path_, dds::default_profiles_file());
    servers_->start(spec);
    server_names_.insert(spec.name);
    spdlog::info("{} on {}:{} (pid {})", spec.name, server.address, server.port,
                 servers_->pid(spec.name));
  }
}

void HostLaunch::connect(dds::Participant& participant) {
  events_ = std::make_unique<dds::Writer<TeamEvent>>(participant, dds::topics::kTeamEvents);
  command_writer_ =
      std::make_unique<dds::Writer<HostCommand>>(participant, dds::topics::kHostCommand);
  status_reader_ = std::make_unique<dds::Reader<HostStatus>>(
      participant, dds::topics::kHostStatus,
      [this](const HostStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
        std::lock_guard<std::mutex> lock(mutex_);
        HostSeen& seen = seen_[s.host().to_string()];
        seen.status = s;
        seen.writer = info.publication_handle;
        seen.lost = false;
      });
  status_reader_->on_liveliness([this](const dds::LivelinessEvent& e) {
    if (e.alive) return;
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [host, seen] : seen_) {
      if (seen.status && seen.writer == e.writer) seen.lost = true;
    }
  });
  // The daemons stop this launch's processes when this writer's liveliness (2 s lease) is lost;
  // asserted from a thread of its own so that a blocking step of the launch (stopping the
  // local processes, writing the report) does not look like a lost launcher.
  const std::string stamp =
      placement_.start_servers ? server_stamp_path(format_servers(placement_.servers)) : "";
  heartbeat_ = std::thread([this, stamp] {
    while (!quit_.load()) {
      command_writer_->raw()->assert_liveliness();
      if (!stamp.empty()) touch(stamp);
      std::this_thread::sleep_for(std::chrono::milliseconds(400));
    }
  });
  if (placement_.start_servers) {
    for (const auto& server : placement_.servers) {
      if (server.host == placement_.local_host) continue;
      const ProcessSpec spec = discovery_server_process(server);
      add_to_command(server.host, spec);
      server_names_.insert(spec.name);
      publish(server.host);
    }
  }
}

bool HostLaunch::manages(const std::string& name) const {
  return server_names_.count(name) != 0 || !placement_.is_local(name);
}

void HostLaunch::add_to_command(const std::string& host, const ProcessSpec& spec) {
  check_fits("process name " + spec.name, spec.name.size(), 32);
  check_fits("the role of " + spec.name, spec.role.size(), 16);
  check_fits("the argument list of " + spec.name, spec.argv.size(), 64);
  auto [it, fresh] = commands_.try_emplace(host);
  HostCommand& c = it->second;
  if (fresh) {
    c.host(host);
    c.launch_id(launch_id_);
    c.run_name(run_name_);
    c.action(HOST_RUN);
    c.restart_delay_s(restart_delay_s_);
    c.max_restarts(static_cast<std::uint32_t>(max_restarts_));
    c.grace_s(3.0);
    c.scenario_text(scenario_text_);
  }
  check_fits("the process list of host " + host, c.processes().size() + 1, 80);
  HostProcess p;
  p.name(spec.name);
  p.role(spec.role);
  p.restart(spec.restart);
  for (const auto& a : portable_argv(spec.argv, bin_dir_, scenario_path_)) {
    check_fits("an argument of " + spec.name, a.size(), 1024);
    p.argv().emplace_back(a);
  }
  c.processes().push_back(p);
  remotes_[spec.name].host = host;
}

void HostLaunch::publish(const std::string& host) {
  const auto it = commands_.find(host);
  if (it != commands_.end() && command_writer_) {
    command_writer_->write(it->second);
  }
}

void HostLaunch::start(const ProcessSpec& spec) {
  const std::string host = placement_.host_of.at(spec.name);
  add_to_command(host, spec);
  publish(host);
}

bool HostLaunch::wait_ready(std::chrono::milliseconds timeout, runtime::StopFlag& stop,
                            std::string* why) {
  const auto deadline = Clock::now() + timeout;
  std::string pending;
  while (Clock::now() < deadline && !stop.requested()) {
    pending.clear();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [host, command] : commands_) {
        const scenario::Host* h = placement_.host(host);
        const auto seen = seen_.find(host);
        if (seen == seen_.end() || !seen->second.status) {
          pending = "host " + host + " (" + h->address() + ") did not answer: is 'coopctl host " +
                    "--name " + host + "' running there, on the same --domain, with discovery " +
                    "servers " + format_servers(placement_.servers) + "?";
          break;
        }
        const HostStatus& s = *seen->second.status;
        if (s.launch_id() != launch_id_) {
          pending = "host " + host + " runs another launch (" + s.detail().to_string() + ")";
          break;
        }
        for (const HostProcess& p : command.processes()) {
          const HostProcessStatus* found = nullptr;
          for (const auto& ps : s.processes()) {
            if (ps.name() == p.name()) found = &ps;
          }
          if (found == nullptr || found->state() == PROCESS_STARTING) {
            pending = "host " + host + " has not started " + p.name().to_string() + " yet";
            break;
          }
          if (found->state() == PROCESS_FAILED || found->state() == PROCESS_EXITED) {
            *why = p.name().to_string() + " on host " + host + " failed to start (exit " +
                   std::to_string(found->exit_code()) + "): " + found->detail().to_string();
            return false;
          }
        }
        if (!pending.empty()) break;
      }
    }
    if (pending.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [host, command] : commands_) {
        spdlog::info("host {}: {} process(es) running; logs on {} in {}/logs", host,
                     command.processes().size(), host,
                     seen_.at(host).status->run_dir().to_string());
      }
      return true;
    }
    stop.wait_until(Clock::now() + std::chrono::milliseconds(50));
  }
  *why = stop.requested() ? "stopped while waiting for the hosts" : pending;
  return false;
}

std::vector<ExitEvent> HostLaunch::poll() {
  std::vector<ExitEvent> events = servers_ ? servers_->poll() : std::vector<ExitEvent>{};
  if (servers_) {
    for (const auto& n : servers_->take_notes()) publish_event(n.kind, n.target, n.detail);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [name, r] : remotes_) {
    const auto seen = seen_.find(r.host);
    if (seen == seen_.end() || !seen->second.status) continue;
    if (seen->second.lost) {
      if (r.running) {
        r.running = false;
        r.detail = "host " + r.host + " lost (its coopctl host's liveliness expired)";
        events.push_back({name, -1, false});
      }
      continue;
    }
    const HostStatus& s = *seen->second.status;
    if (s.launch_id() != launch_id_) continue;
    for (const auto& ps : s.processes()) {
      if (ps.name().to_string() != name) continue;
      if (ps.exits() > r.exits_seen) {
        r.exits_seen = ps.exits();
        r.detail = ps.detail().to_string();
        events.push_back({name, ps.exit_code(), ps.restarted()});
      }
      r.running = ps.state() == PROCESS_RUNNING;
      r.restarts = ps.restarts();
    }
  }
  return events;
}

bool HostLaunch::inject(const std::string& name, int sig,
                        std::optional<std::chrono::milliseconds> restart_after,
                        const std::string& why) {
  const auto it = remotes_.find(name);
  if (it == remotes_.end()) return false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!it->second.running) return false;
  }
  HostCommand& c = commands_.at(it->second.host);
  HostSignal s;
  s.id(++next_signal_);
  s.process(name);
  s.signal(sig);
  s.restart_after_s(restart_after ? static_cast<double>(restart_after->count()) / 1000.0 : -1.0);
  s.why(why.substr(0, 64));
  auto& list = c.signals();
  if (list.size() >= 16) list.erase(list.begin());
  list.push_back(s);
  publish(it->second.host);
  return true;
}

std::string HostLaunch::last_log_line(const std::string& name) const {
  if (server_names_.count(name) != 0 && servers_ && remotes_.count(name) == 0) {
    return servers_->last_log_line(name);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = remotes_.find(name);
  return it == remotes_.end() ? std::string() : it->second.detail;
}

int HostLaunch::restarts(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = remotes_.find(name);
  if (it != remotes_.end()) return static_cast<int>(it->second.restarts);
  return servers_ ? servers_->restarts(name) : 0;
}

std::size_t HostLaunch::running_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = 0;
  for (const auto& [name, r] : remotes_) {
    n += r.running && server_names_.count(name) == 0 ? 1 : 0;
  }
  return n;
}

void HostLaunch::request_stop(std::chrono::milliseconds grace) {
  for (auto& [host, c] : commands_) {
    c.action(HOST_STOP);
    c.grace_s(static_cast<double>(grace.count()) / 1000.0);
    publish(host);
  }
}

void HostLaunch::wait_stopped(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  std::vector<std::string> waiting;
  do {
    waiting.clear();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [host, c] : commands_) {
        const auto seen = seen_.find(host);
        if (seen == seen_.end() || !seen->second.status || seen->second.lost) continue;
        const HostStatus& s = *seen->second.status;
        if (s.launch_id() == launch_id_ && s.state() != HOST_IDLE) waiting.push_back(host);
      }
    }
    if (waiting.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  } while (Clock::now() < deadline);
  for (const auto& host : waiting) {
    spdlog::warn("host {} did not report its processes stopped within {} ms", host,
                 timeout.count());
  }
  if (servers_) servers_->stop_all(std::chrono::milliseconds(2000));
}

void HostLaunch::publish_event(const std::string& kind, const std::string& target,
                               const std::string& detail) {
  if (!events_) return;
  TeamEvent e;
  e.kind(kind.substr(0, 16));
  e.target(target.substr(0, 32));
  e.detail(detail.substr(0, 160));
  events_->write(e);
}

}  // namespace coop::coopctl
