#include "scale.hpp"

#include <signal.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/topics.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "coop/scenario/scenario.hpp"
#include "latency.hpp"
#include "local_discovery_server.hpp"
#include "scale_stats.hpp"
#include "supervisor.hpp"
#include "team_plan.hpp"

#ifndef COOP_SCENARIOS_DIR
#error "COOP_SCENARIOS_DIR must be defined by the build"
#endif

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

struct ScaleOptions {
  std::vector<int> sizes = {4, 10, 30, 50};
  double window_s = 10.0;          ///< steady window (CPU, memory at its end)
  double settle_min_s = 3.0;       ///< the window starts at least this long after the launch
  double settle_timeout_s = 30.0;  ///< ... and at most this long, matched or not
  std::string base = std::string(COOP_SCENARIOS_DIR) + "/paper_gazebo.txtpb";
  std::string out;
  std::string json;
  std::string bin_dir;
  std::string profile;
  int domain = -1;
  std::vector<std::string> modes = {"simple", "server"};  ///< discovery modes to measure
};

// Discovery through a Fast DDS discovery server: one server on 127.0.0.1 (started here), every
// participant of the team a client of it (local_discovery_server.hpp).

/// Every endpoint and participant of the domain, as builtin discovery reports them.
class Graph : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    const std::string prefix = dds::participant_key(info.info.m_guid.guidPrefix);
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
      names_[prefix] = info.info.m_participantName.to_string();
      return;
    }
    names_.erase(prefix);
    for (auto it = endpoints_.begin(); it != endpoints_.end();) {
      it = it->second.participant == prefix ? endpoints_.erase(it) : std::next(it);
    }
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               rtps::ReaderDiscoveryInfo&& info) override {
    update(info.info, false, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }
  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    update(info.info, true, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }
  /// Adds one of this participant's own endpoints (builtin discovery reports remote ones).
  void add_local(scale::Endpoint e, const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    names_[e.participant] = name;
    endpoints_[e.guid] = std::move(e);
  }
  /// Expected matches by participant name.
  std::map<std::string, scale::ExpectedMatches> expected() const {
    std::vector<scale::Endpoint> list;
    std::map<std::string, std::string> names;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& [guid, e] : endpoints_) {
        list.push_back(e);
      }
      names = names_;
    }
    std::map<std::string, scale::ExpectedMatches> out;
    for (const auto& [prefix, m] : scale::expected_matches(list)) {
      const auto it = names.find(prefix);
      if (it != names.end()) {
        out[it->second] = m;
      }
    }
    return out;
  }

 private:
  template <class ProxyData>
  void update(const ProxyData& d, bool writer, bool removed) {
    const std::string guid = dds::endpoint_key(d.guid());
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) {
      endpoints_.erase(guid);
      return;
    }
    scale::Endpoint e;
    e.guid = guid;
    e.participant = dds::participant_key(d.guid().guidPrefix);
    e.topic = d.topicName().to_string();
    e.type = d.typeName().to_string();
    e.writer = writer;
    e.qos = dds::matching_qos(d.m_qos);
    endpoints_[guid] = std::move(e);
  }

  mutable std::mutex mutex_;
  std::map<std::string, std::string> names_;  ///< GUID prefix -> participant name
  std::map<std::string, scale::Endpoint> endpoints_;
};

/// One of our own endpoints as the graph needs it (builtin discovery reports remote ones).
scale::Endpoint local_endpoint(fdds::DataReader& reader, dds::Participant& participant,
                               const std::string& topic, const std::string& type) {
  const fdds::DataReaderQos q = reader.get_qos();
  scale::Endpoint e;
  e.guid = dds::endpoint_key(reader.guid());
  e.participant = dds::participant_key(participant.raw()->guid().guidPrefix);
  e.topic = topic;
  e.type = type;
  e.writer = false;
  e.qos = dds::matching_qos(q);
  return e;
}

/// End to end of the samples a reader callback receives (receive time = wall clock here),
/// while active.
class ChainTap {
 public:
  void set_active(bool active) { active_.store(active); }
  void add(const std::string& topic, const coop::Header& h, std::uint32_t robot_id) {
    if (!active_.load()) {
      return;
    }
    latency::SampleStamp s;
    s.received_ns = runtime::wall_time_ns();
    s.sender = h.sender().to_string();
    s.key = std::to_string(robot_id);
    s.seq = h.seq();
    s.sent_ns = h.wall_time_ns();
    s.origin_ns = h.origin().wall_time_ns();
    s.origin_sender = h.origin().sender().to_string();
    s.origin_seq = h.origin().seq();
    std::lock_guard<std::mutex> lock(mutex_);
    collector_.add(topic, s);
  }
  latency::Report report() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return collector_.report();
  }

 private:
  std::atomic<bool> active_{false};
  mutable std::mutex mutex_;
  latency::Collector collector_;
};

struct StatusLog {
  std::mutex mutex;
  std::vector<scale::StatusSample> samples;
  std::map<std::string, std::string> roles;
};

std::string machine_text() {
  std::string model;
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  utsname u{};
  uname(&u);
  return std::to_string(std::thread::hardware_concurrency()) + " cores (" + model + "), " +
         u.sysname + " " + u.release;
}

double load_1min() {
  double l[1] = {0.0};
  return getloadavg(l, 1) == 1 ? l[0] : -1.0;
}

/// Sleeps `s` seconds or until a stop; false when stopped.
bool pause(runtime::StopFlag& stop, double s) {
  return !stop.wait_until(std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(s)));
}

struct Snapshot {
  std::map<pid_t, std::uint64_t> ticks;  ///< utime + stime
};

Snapshot cpu_snapshot(const std::vector<pid_t>& pids) {
  Snapshot s;
  for (const pid_t pid : pids) {
    if (const auto st = scale::read_proc_stat(pid)) {
      s.ticks[pid] = st->utime_ticks + st->stime_ticks;
    }
  }
  return s;
}

/// The launch child and everything under it.
std::vector<pid_t> team_pids(pid_t launcher) {
  std::vector<pid_t> pids = scale::descendants(launcher, scale::list_processes());
  pids.insert(pids.begin(), launcher);
  return pids;
}

/// One team size: generate, launch, measure, stop, read the recording.
scale::ScaleRun measure(int n, const std::string& mode, const ScaleOptions& o,
                        const scenario::Scenario& base, const fs::path& dir,
                        runtime::StopFlag& stop) {
  scale::ScaleRun run;
  run.ugvs = n;
  run.discovery_mode = mode;
  const bool server = mode == "server";
  Supervisor infra(fs::absolute(dir).string(), 0);
  std::string profile = o.profile;
  if (server) {
    fs::create_directories(dir);
    // The variables reach coopctl launch and every process of the team, and our participant.
    start_local_discovery_server(infra, 20000 + o.domain);
    profile = dds::kHostsProfile;
  }
  run.cores = static_cast<int>(std::thread::hardware_concurrency());
  run.run_dir = fs::absolute(dir).string();
  fs::create_directories(dir);
  const scenario::Scenario s = scale::scale_scenario(base, n);
  run.scenario = (fs::absolute(dir) / "scenario.txtpb").string();
  {
    std::string text;
    google::protobuf::TextFormat::PrintToString(s, &text);
    std::ofstream f(run.scenario);
    f << "# " << o.base << " with " << n << " UGVs (coopctl scale)\n" << text;
    if (!f) {
      throw std::runtime_error("cannot write " + run.scenario);
    }
  }
  LaunchOptions lo;
  lo.bin_dir = o.bin_dir;
  lo.scenario_path = run.scenario;
  lo.time_mode = "realtime";
  lo.domain = o.domain;
  lo.profile = profile;
  lo.recording_path = (fs::absolute(dir) / "recording.mcap").string();
  const std::vector<ProcessSpec> plan = plan_team(s, lo);
  std::map<std::string, std::string> plan_roles;
  for (const ProcessSpec& p : plan) {
    plan_roles[p.name] = p.role;
  }
  run.expected_agents = static_cast<int>(plan.size());

  // Our participant exists before the team: builtin discovery then reports every endpoint. With
  // a discovery server it is a super client: a plain client would learn only of the endpoints
  // that match its own, and so expect too few matches of every agent.
  Graph graph;  // outlives the participant, which calls it
  dds::ParticipantOptions po{o.domain, profile, "", "coopctl_scale"};
  po.discovery_super_client = server;
  dds::Participant participant(po);
  participant.peers().forward_to(&graph);
  StatusLog log;
  dds::Reader<coop::AgentStatus> status(participant, dds::topics::kAgentStatus,
                                        [&](const coop::AgentStatus& a, const fdds::SampleInfo&) {
                                          scale::StatusSample sample;
                                          sample.agent = a.agent().to_string();
                                          sample.wall_ns = a.header().wall_time_ns();
                                          sample.writers = a.writers();
                                          sample.readers = a.readers();
                                          sample.matched_readers = a.matched_readers();
                                          sample.matched_writers = a.matched_writers();
                                          std::lock_guard<std::mutex> lock(log.mutex);
                                          log.samples.push_back(std::move(sample));
                                          log.roles[a.agent().to_string()] = a.role().to_string();
                                        });
  graph.add_local(
      local_endpoint(*status.raw(), participant, std::string(dds::topics::kAgentStatus.info.name),
                     std::string(dds::topics::kAgentStatus.info.type_name)),
      "coopctl_scale");
  // The chain's last hop as a light consumer sees it (only during the steady window).
  ChainTap tap;
  const std::string chain_topic =
      s.ideal_kinematics() ? "coop/sim/ugv_velocity" : "coop/ugv/wheel_cmd";
  std::unique_ptr<dds::Reader<coop::WheelSpeedCommand>> wheel_tap;
  std::unique_ptr<dds::Reader<coop::UgvVelocityCommand>> actuation_tap;
  if (s.ideal_kinematics()) {
    actuation_tap = std::make_unique<dds::Reader<coop::UgvVelocityCommand>>(
        participant, dds::topics::kUgvActuation,
        [&](const coop::UgvVelocityCommand& m, const fdds::SampleInfo&) {
          tap.add(chain_topic, m.header(), m.robot_id());
        });
    graph.add_local(local_endpoint(*actuation_tap->raw(), participant, chain_topic,
                                   std::string(dds::topics::kUgvActuation.info.type_name)),
                    "coopctl_scale");
  } else {
    wheel_tap = std::make_unique<dds::Reader<coop::WheelSpeedCommand>>(
        participant, dds::topics::kWheelCmd,
        [&](const coop::WheelSpeedCommand& m, const fdds::SampleInfo&) {
          tap.add(chain_topic, m.header(), m.robot_id());
        });
    graph.add_local(local_endpoint(*wheel_tap->raw(), participant, chain_topic,
                                   std::string(dds::topics::kWheelCmd.info.type_name)),
                    "coopctl_scale");
  }
  const auto expected_agents = [&] {
    const auto all = graph.expected();
    std::map<std::string, scale::ExpectedMatches> out;
    for (const ProcessSpec& p : plan) {
      const auto it = all.find(p.name);
      // An agent not discovered yet still counts: it cannot match nothing.
      out[p.name] = it != all.end() ? it->second : scale::ExpectedMatches{1, 1, 1, 1, 0};
    }
    return out;
  };
  const auto samples = [&] {
    std::lock_guard<std::mutex> lock(log.mutex);
    return log.samples;
  };

  run.load_before = load_1min();
  Supervisor sup(run.run_dir, 0);
  const double launch_duration_s = o.settle_timeout_s + o.window_s + 30.0;
  std::vector<std::string> argv = {o.bin_dir + "/agents/coopctl/coopctl",
                                   "launch",
                                   run.scenario,
                                   "--out",
                                   run.run_dir,
                                   "--duration",
                                   std::to_string(launch_duration_s),
                                   "--domain",
                                   std::to_string(o.domain),
                                   "--time-mode",
                                   "realtime",
                                   "--bin-dir",
                                   o.bin_dir};
  if (!profile.empty()) {
    argv.insert(argv.end(), {"--profile", profile});
  }
  const std::int64_t start_ns = runtime::wall_time_ns();
  sup.start({"launch", "launcher", argv, false});
  const pid_t launcher = sup.pid("launch");
  spdlog::info("N = {}: coopctl launch (pid {}) of {} processes on domain {}; log {}", n, launcher,
               plan.size(), o.domain, sup.log_path("launch"));

  // Settle: every agent reported and fully matched (or the timeout), at least settle_min_s.
  const auto t_launch = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_launch).count();
  };
  bool exited = false;
  while (!stop.requested() && elapsed() < o.settle_timeout_s) {
    pause(stop, 0.1);
    if (!sup.poll().empty()) {
      exited = true;
      break;
    }
    if (elapsed() >= o.settle_min_s &&
        scale::discovery(expected_agents(), samples(), start_ns).complete) {
      break;
    }
  }
  if (exited || stop.requested()) {
    run.notes.push_back(exited ? "coopctl launch exited early: " + sup.last_log_line("launch")
                               : "interrupted");
    return run;
  }
  spdlog::info("N = {}: {} after {:.1f} s; measuring for {:.1f} s", n,
               scale::discovery(expected_agents(), samples(), start_ns).complete
                   ? "every agent matched"
                   : "not every agent matched",
               elapsed(), o.window_s);

  // The steady window: CPU of every process, then memory and threads at its end.
  std::vector<pid_t> pids = team_pids(launcher);
  if (server && infra.pid("discovery_server") > 0) {
    pids.push_back(infra.pid("discovery_server"));
  }
  const Snapshot before = cpu_snapshot(pids);
  const auto w0 = std::chrono::steady_clock::now();
  LogWindow window;  // the recording's messages of the steady window: rates and losses
  window.from_ns = static_cast<std::uint64_t>(runtime::wall_time_ns());
  tap.set_active(true);
  pause(stop, o.window_s);
  tap.set_active(false);
  window.to_ns = static_cast<std::uint64_t>(runtime::wall_time_ns());
  const Snapshot after = cpu_snapshot(pids);
  run.window_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const double tick_s = 1.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
  const auto launcher_stat = scale::read_proc_stat(launcher);
  double team_s = 0.0;
  double all_s = 0.0;
  std::set<std::string> roles_with_threads;
  for (const pid_t pid : pids) {
    scale::ProcessFigures p;
    p.pid = pid;
    const std::vector<std::string> cmd = scale::read_cmdline(pid);
    const bool is_server = server && pid == infra.pid("discovery_server");
    p.name = pid == launcher ? "coopctl" : is_server ? "discovery_server" : scale::agent_name(cmd);
    const auto role = plan_roles.find(p.name);
    p.role = pid == launcher            ? "launcher"
             : is_server                ? "discovery"
             : role != plan_roles.end() ? role->second
                                        : p.name;
    const auto b = before.ticks.find(pid);
    const auto a = after.ticks.find(pid);
    const auto st = scale::read_proc_stat(pid);
    if (st && launcher_stat) {
      p.start_s =
          (static_cast<double>(st->start_ticks) - static_cast<double>(launcher_stat->start_ticks)) *
          tick_s;
      if (pid != launcher) {
        run.last_start_s = std::max(run.last_start_s, p.start_s);
      }
    }
    const scale::ProcMemory m = scale::read_proc_memory(pid);
    p.threads = scale::count_threads(pid);
    p.read = b != before.ticks.end() && a != after.ticks.end() && m.pss_kb >= 0.0 && p.threads > 0;
    if (!p.read) {
      run.notes.push_back("process " + p.name + " (pid " + std::to_string(pid) +
                          ") not measured over the whole window");
    } else {
      p.pss_mb = m.pss_kb / 1024.0;
      p.rss_mb = m.rss_kb / 1024.0;
      p.cpu_s = static_cast<double>(a->second - b->second) * tick_s;
      all_s += p.cpu_s;
      if (p.role != "launcher" && p.role != "recorder" && p.role != "discovery") {
        team_s += p.cpu_s;
      }
      if (roles_with_threads.insert(p.role).second) {
        std::map<std::string, int> names;
        for (const std::string& t : scale::thread_names(pid)) {
          ++names[t];
        }
        std::string list;
        for (const auto& [t, k] : names) {
          list += (list.empty() ? "" : ", ") + t + (k > 1 ? " x" + std::to_string(k) : "");
        }
        run.notes.push_back("threads of " + p.name + ": " + list);
      }
    }
    run.process_figures.push_back(p);
  }
  run.processes = static_cast<int>(run.process_figures.size());
  const double cores = std::max(1, run.cores);
  run.cpu_team_pct = 100.0 * team_s / (run.window_s * cores);
  run.cpu_all_pct = 100.0 * all_s / (run.window_s * cores);
  run.roles = scale::summarize_roles(run.process_figures, run.window_s);

  run.discovery = scale::discovery(expected_agents(), samples(), start_ns);
  {
    std::lock_guard<std::mutex> lock(log.mutex);
    run.agents_found = static_cast<int>(log.roles.size());
  }
  run.load_after = load_1min();

  // Stop the team (coopctl launch stops it in order and writes its report), then read the
  // recording: rates and losses of every stream, and the chain.
  sup.signal("launch", SIGINT);
  const auto stop_by = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (sup.running("launch") && std::chrono::steady_clock::now() < stop_by) {
    sup.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sup.stop_all(std::chrono::milliseconds(3000));
  infra.stop_all(std::chrono::milliseconds(2000));
  if (server) {
    forget_local_discovery_server();
  }
  latency::Report report;
  try {
    latency::Report whole;
    report = latency_from_mcap(lo.recording_path, {}, window, &whole);
    for (const auto& f : whole.topics) {
      run.lost_whole_run += f.lost;
    }
  } catch (const std::exception& e) {
    run.notes.push_back(std::string("recording not read: ") + e.what());
    return run;
  }
  run.rates_hold = true;
  for (const auto& t : dds::all_topics()) {
    const std::string topic(t.name);
    const auto nominal = scale::nominal_rate_hz(topic, s);
    if (!nominal) {
      continue;
    }
    std::uint64_t streams = 1;
    if (topic == dds::topics::kAgentStatus.info.name) {
      streams = plan.size();
    } else if (t.keyed) {
      streams = static_cast<std::uint64_t>(n);
    }
    std::vector<double> rates;
    std::uint64_t samples_n = 0;
    std::uint64_t lost = 0;
    if (const latency::TopicFigures* f = report.find(topic)) {
      for (const auto& st : f->streams) {
        rates.push_back(st.rate_hz);
      }
      samples_n = f->samples;
      lost = f->lost;
    }
    run.streams.push_back(scale::check_stream(topic, *nominal, streams, rates, samples_n, lost));
    run.rates_hold = run.rates_hold && run.streams.back().holds;
  }
  for (const auto& f : report.topics) {
    run.lost += f.lost;
  }
  run.chain_topic = chain_topic;
  {
    const latency::Report tapped = tap.report();
    if (const latency::TopicFigures* f = tapped.find(chain_topic)) {
      run.tap_chain_samples = f->e2e_first_us.count;
      run.tap_chain_p50_us = f->e2e_first_us.p50;
      run.tap_chain_p99_us = f->e2e_first_us.p99;
    }
  }
  {
    std::ifstream sim_log(fs::path(run.run_dir) / "logs" / "sim.log");
    std::stringstream text;
    text << sim_log.rdbuf();
    if (!scale::parse_sim_chain(text.str(), run.sim_chain_samples, run.sim_chain_p50_us,
                                run.sim_chain_p99_us)) {
      run.notes.push_back("the simulator logged no chain figures (logs/sim.log)");
    }
  }
  if (const latency::TopicFigures* f = report.find(run.chain_topic)) {
    run.chain_samples = f->e2e_first_us.count;
    run.chain_p50_us = f->e2e_first_us.p50;
    run.chain_p99_us = f->e2e_first_us.p99;
  }
  for (const std::string& note : report.notes) {
    run.notes.push_back("recording: " + note);
  }
  return run;
}

}  // namespace

int scale_command(int argc, char** argv) {
  runtime::setup_logging("coopctl", spdlog::level::info);
  ScaleOptions o;
  {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    o.bin_dir = ec ? "." : exe.parent_path().parent_path().parent_path().string();
  }
  std::string sizes = "4,10,30,50";
  runtime::OptionParser parser(
      "coopctl scale",
      "Launches teams of N UGVs in real time and measures discovery time, memory (PSS, "
      "threads) per process, CPU of the team, rates and losses of every stream.");
  parser.add("ugvs", "comma-separated team sizes (1..64)", &sizes);
  parser.add("duration", "steady measurement window per team, s", &o.window_s);
  parser.add("settle-min", "the window starts at least this long after the launch, s",
             &o.settle_min_s);
  parser.add("settle-timeout", "longest wait for every agent to be matched, s",
             &o.settle_timeout_s);
  parser.add("base", "base scenario (its UGVs are replaced by N on a circle)", &o.base);
  parser.add("out", "folder for the runs (default runs/scale-<time>)", &o.out);
  parser.add("json", "write the figures to this JSON file", &o.json);
  parser.add("domain", "DDS domain (default 200 + pid % 32)", &o.domain);
  parser.add("profile", "participant profile of the team", &o.profile);
  parser.add("bin-dir", "build tree with the executables", &o.bin_dir);
  std::string modes = discovery_server_available() ? "simple,server" : "simple";
  parser.add("discovery",
             "comma-separated discovery modes: simple (multicast) | server (a Fast DDS discovery "
             "server on 127.0.0.1; default when fast-discovery-server is installed)",
             &modes);
  try {
    if (!parser.parse(argc, argv)) {
      std::fputs(parser.usage().c_str(), stdout);
      return 0;
    }
    o.sizes = scale::parse_sizes(sizes);
    o.modes.clear();
    std::stringstream list(modes);
    for (std::string m; std::getline(list, m, ',');) {
      if (m != "simple" && m != "server") {
        throw std::invalid_argument("--discovery: '" + m + "' is not simple or server");
      }
      if (m == "server" && !discovery_server_available()) {
        throw std::invalid_argument(std::string("--discovery server: ") + kDiscoveryServerProgram +
                                    " is not installed");
      }
      o.modes.push_back(m);
    }
    if (o.modes.empty()) {
      throw std::invalid_argument("--discovery: no mode given");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl scale: error: %s\n", e.what());
    return 2;
  }
  if (!parser.positional().empty() || !(o.window_s > 0.0) || !(o.settle_min_s >= 0.0) ||
      !(o.settle_timeout_s >= o.settle_min_s)) {
    std::fprintf(stderr,
                 "usage: coopctl scale [--ugvs 4,10,30,50] [--duration S (> 0)] [--json F] "
                 "[--settle-min S <= --settle-timeout S] ...\n");
    return 2;
  }
  if (o.domain < 0) {
    // Not 232: its highest participant ids' ports would pass 65535 (a 50-UGV team has 58).
    o.domain = 200 + static_cast<int>(getpid() % 32);
  }
  scenario::Scenario base;
  try {
    base = scenario::load_scenario_file(o.base);
  } catch (const std::exception& e) {
    spdlog::error("coopctl scale: base scenario: {}", e.what());
    return 1;
  }
  if (o.out.empty()) {
    char stamp[32];
    const std::time_t t = std::time(nullptr);
    std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&t));
    o.out = (fs::path("runs") / (std::string("scale-") + stamp)).string();
  }
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  dds::route_fastdds_log_to_spdlog();
  const std::string machine = machine_text();
  std::printf("scale: %s; base %s; window %.1f s; domain %d; discovery: %s\n", machine.c_str(),
              o.base.c_str(), o.window_s, o.domain, modes.c_str());
  std::fflush(stdout);
  std::vector<scale::ScaleRun> runs;
  for (const int n : o.sizes) {
    if (stop.requested()) {
      break;
    }
    for (const std::string& mode : o.modes) {
      if (stop.requested()) {
        break;
      }
      try {
        runs.push_back(measure(n, mode, o, base,
                               fs::path(o.out) / ("n" + std::to_string(n) + "-" + mode), stop));
      } catch (const std::exception& e) {
        spdlog::error("coopctl scale: N = {}, {} discovery: {}", n, mode, e.what());
        return 1;
      }
      std::fputs(scale::format_table({runs.back()}).c_str(), stdout);
      std::fflush(stdout);
    }
  }
  std::printf("\n%s", scale::format_table(runs).c_str());
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    f << scale::to_json(runs, machine);
    f.close();
    if (!f) {
      spdlog::error("coopctl scale: cannot write '{}'", o.json);
      return 1;
    }
    std::printf("figures written to %s\n", o.json.c_str());
  }
  bool ok = runs.size() == o.sizes.size() * o.modes.size();
  for (const auto& r : runs) {
    ok = ok && r.discovery.complete && r.agents_found == r.expected_agents && r.lost == 0;
  }
  return ok ? 0 : 4;
}

}  // namespace coop::coopctl
