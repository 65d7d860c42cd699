// coopctl: launch, supervise and inspect a coop team.
//   coopctl launch SCENARIO [--time-mode realtime|lockstep] [--duration S] [--out DIR] ...
//   coopctl plan SCENARIO        print the process layout without starting anything
//   coopctl topic list|echo|hz   the topic table; print or measure a topic of a running team
//   coopctl mission [show]       show or change a running team's mission
//   coopctl export LOG --csv DIR one CSV per recorded topic
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>

#include "bench.hpp"
#include "campaign.hpp"
#include "compare.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/shm_reclaim.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "coop/mcap/csv_export.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/realtime.hpp"
#include "coop/runtime/stop.hpp"
#include "coop/scenario/scenario.hpp"
#include "discovery_probe.hpp"
#include "faults.hpp"
#include "host_daemon.hpp"
#include "host_launch.hpp"
#include "host_placement.hpp"
#include "kill_cmd.hpp"
#include "latency.hpp"
#include "mission_cmd.hpp"
#include "report.hpp"
#include "scale.hpp"
#include "supervisor.hpp"
#include "sweep_cmd.hpp"
#include "team_plan.hpp"
#include "topic_tools.hpp"

namespace {

namespace fs = std::filesystem;
using coop::coopctl::LaunchOptions;
using coop::coopctl::ProcessSpec;

int usage(int code) {
  std::fputs(
      "usage: coopctl COMMAND ...\n"
      "  launch SCENARIO [options]   start and supervise the team; Ctrl-C stops it\n"
      "  plan SCENARIO [options]     print the process layout only\n"
      "  topic list                  every topic: name, type, QoS profile, rate\n"
      "  topic echo TOPIC [options]  print a running team's samples, field by field\n"
      "  topic hz TOPIC [options]    rate, gaps and losses of a topic (per robot if keyed)\n"
      "  topic info [TOPIC]          who writes and reads it (discovery), their QoS, the pairs\n"
      "                              that cannot match (exit 4 if any)\n"
      "  mission [show] [changes]    show / change the mission live (--scheme 2a ...)\n"
      "  report RUN_DIR|FILE.mcap    summary.json + PNG plots (into RUN_DIR/report)\n"
      "  latency RUN_DIR|FILE.mcap | --live [--domain D] [--duration S] [--json FILE]\n"
      "                              per-topic hop/end-to-end latency, jitter, losses\n"
      "  latency --ping [--rate HZ] [--count K] [--payload B] [--qos Q] | --pong\n"
      "                              round trip of a link (RTT, RTT/2, losses), no common clock\n"
      "  sweep SCENARIO --grid 'KEY=V1,V2;...' [--duration S] [--out DIR]  a launch per cell of\n"
      "                              QoS x team size x rates: sweep.csv, table, plots\n"
      "  scale [--ugvs 4,10,30,50] [--duration S] [--json F]  discovery time, memory, CPU,\n"
      "                              rates and losses of real-time teams of N UGVs\n"
      "  bench [--json FILE] [--rate HZ] [--samples N]  one-hop baseline: ddsperf, bare Fast\n"
      "                              DDS, coop (in a loopback-only network namespace)\n"
      "  discovery-probe [--processes P] [--server] [--json F]  the floor under discovery:\n"
      "                              P bare processes, when each has matched all the others\n"
      "  export RUN_DIR|FILE.mcap --csv DIR [--topics a,b]  one CSV per topic\n"
      "  compare RUN_A RUN_B [--labels A,B] [--out DIR]  two runs side by side (table, plot)\n"
      "  faults SCENARIO --events K --seed S [--json FILE]  run a fault campaign, judge it\n"
      "  kill ROLE[:ID]|NAME [--signal KILL|TERM|STOP|CONT] [--restart-after S] [--domain D]\n"
      "                              inject a fault into the team a launch is running\n"
      "  host --name H [--domain D] [--interface ADDR] [--discovery-servers A:P;B:P]\n"
      "                              host daemon: runs what launches place on host H\n"
      "launch/plan options: --time-mode realtime|lockstep, --duration S, --out DIR,\n"
      "  --domain N, --profile NAME, --log-level L, --bin-dir DIR, --restart-delay S,\n"
      "  several hosts: --host NAME, --discovery-servers A:P;B:P, --hosts-timeout S\n",
      code == 0 ? stdout : stderr);
  return code;
}

std::string default_bin_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  // <build>/agents/coopctl/coopctl
  return ec ? std::string(".") : exe.parent_path().parent_path().parent_path().string();
}

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

int topic_list() {
  std::printf("%-28s %-28s %-9s %8s %9s %s\n", "topic", "type", "qos", "rate_hz", "deadline",
              "key");
  for (const auto& t : coop::dds::all_topics()) {
    std::printf("%-28s %-28s %-9s %8.1f %9.3f %s\n", std::string(t.name).c_str(),
                std::string(t.type_name).c_str(), std::string(t.qos).c_str(), t.rate_hz,
                t.deadline_s, t.keyed ? "robot/agent" : "-");
  }
  return 0;
}

/// coopctl topic echo|hz TOPIC [options]; argv[0] is "echo" or "hz".
int topic_tool(const std::string& which, int argc, char** argv) {
  coop::coopctl::TopicToolOptions o;
  coop::runtime::OptionParser parser("coopctl topic " + which + " TOPIC");
  parser.add("domain", "DDS domain of the team", &o.domain);
  parser.add("profile", "participant profile", &o.profile);
  int robot = -1;
  parser.add("robot", "keyed topics: only this robot id", &robot);
  parser.add("duration",
             which == "info" ? "listen to discovery this long, s (default 2)"
                             : "stop after this many s (default: Ctrl-C)",
             &o.duration_s);
  unsigned count = 0;
  if (which == "info") {
    // TOPIC optional: every topic.
  } else if (which == "echo") {
    parser.add("count", "stop after this many samples", &count);
    parser.add_flag("csv", "one CSV row per sample", &o.csv);
  } else {
    parser.add("window", "report period, s", &o.window_s);
  }
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl topic " + which)) {
    return *rc;
  }
  if (which == "info" && parser.positional().size() <= 1) {
    return coop::coopctl::topic_info(
        parser.positional().empty() ? std::string() : parser.positional()[0], o);
  }
  if (parser.positional().size() != 1) {
    std::fprintf(stderr, "coopctl topic %s: exactly one TOPIC expected\n", which.c_str());
    return 2;
  }
  o.robot_id = robot;
  o.count = count;
  return which == "echo" ? coop::coopctl::topic_echo(parser.positional()[0], o)
                         : coop::coopctl::topic_hz(parser.positional()[0], o);
}

/// coopctl export RUN_DIR|FILE.mcap --csv DIR [--topics a,b]
int export_csv(int argc, char** argv) {
  std::string dir;
  std::string topics_arg;
  coop::runtime::OptionParser parser("coopctl export RUN_DIR|FILE.mcap");
  parser.add("csv", "folder for the CSV files (required)", &dir);
  parser.add("topics", "comma-separated topics (default: all)", &topics_arg);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl export")) {
    return *rc;
  }
  if (parser.positional().size() != 1 || dir.empty()) {
    std::fprintf(stderr, "usage: coopctl export RUN_DIR|FILE.mcap --csv DIR [--topics a,b]\n");
    return 2;
  }
  const std::string target = parser.positional()[0];
  const fs::path in =
      fs::is_directory(target) ? fs::path(target) / "recording.mcap" : fs::path(target);
  std::set<std::string> topics;
  std::stringstream list(topics_arg);
  for (std::string t; std::getline(list, t, ',');) {
    if (!t.empty()) {
      topics.insert(t);
    }
  }
  try {
    const auto r = coop::mcap::export_csv(in.string(), dir, topics);
    for (const auto& w : r.warnings) {
      std::fprintf(stderr, "coopctl export: warning: %s\n", w.c_str());
    }
    for (const auto& e : r.errors) {
      std::fprintf(stderr, "coopctl export: error: %s\n", e.c_str());
    }
    unsigned long long rows = 0;
    for (const auto& f : r.files) {
      rows += f.rows;
      if (f.undecodable > 0) {
        std::fprintf(stderr, "coopctl export: %s: %llu sample(s) not decodable (first: %s)\n",
                     f.topic.c_str(), static_cast<unsigned long long>(f.undecodable),
                     f.first_failure.c_str());
      }
    }
    std::printf("%zu CSV file(s), %llu rows in %s\n", r.files.size(), rows,
                fs::absolute(dir).c_str());
    return r.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl export: %s: %s\n", in.c_str(), e.what());
    return 1;
  }
}

/// coopctl compare RUN_A RUN_B [--labels A,B] [--out DIR]
int compare(int argc, char** argv) {
  coop::runtime::setup_logging("coopctl", spdlog::level::info);
  std::string labels_arg;
  std::string out;
  coop::runtime::OptionParser parser("coopctl compare RUN_A RUN_B");
  parser.add("labels", "names of the two runs in the table (default: their scenarios)",
             &labels_arg);
  parser.add("out", "folder for compare.md and compare.png (default RUN_A/compare)", &out);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl compare")) {
    return *rc;
  }
  if (parser.positional().size() != 2) {
    std::fprintf(stderr, "usage: coopctl compare RUN_A RUN_B [--labels A,B] [--out DIR]\n");
    return 2;
  }
  std::vector<std::string> labels;
  std::stringstream list(labels_arg);
  for (std::string l; std::getline(list, l, ',');) labels.push_back(l);
  if (!labels.empty() && labels.size() != 2) {
    std::fprintf(stderr, "coopctl compare: --labels needs two names\n");
    return 2;
  }
  std::vector<coop::coopctl::RunSeries> runs(2);
  std::vector<coop::summary::RunSummary> sums(2);
  std::vector<coop::coopctl::RunFigures> figures;
  for (std::size_t k = 0; k < 2; ++k) {
    const std::string target = parser.positional()[k];
    const fs::path in =
        fs::is_directory(target) ? fs::path(target) / "recording.mcap" : fs::path(target);
    try {
      runs[k] = coop::coopctl::load_run(in.string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "coopctl compare: %s: %s\n", in.c_str(), e.what());
      return 1;
    }
    for (const auto& w : runs[k].warnings) spdlog::warn("{}: {}", in.string(), w);
    sums[k] = coop::coopctl::summarize(runs[k]);
    figures.push_back(coop::coopctl::run_figures(labels.empty() ? runs[k].scenario : labels[k],
                                                 runs[k], sums[k]));
  }
  if (out.empty()) {
    const std::string a = parser.positional()[0];
    out = ((fs::is_directory(a) ? fs::path(a) : fs::path(a).parent_path()) / "compare").string();
  }
  const auto files =
      coop::coopctl::write_comparison(figures, {&runs[0], &runs[1]}, {&sums[0], &sums[1]}, out);
  std::printf("%s\ncomparison: %s (%zu files)\n", coop::coopctl::comparison_table(figures).c_str(),
              fs::absolute(out).c_str(), files.size());
  return 0;
}

void print_plan(const std::vector<ProcessSpec>& plan) {
  std::printf("process layout (%zu processes):\n", plan.size());
  for (const auto& p : plan) {
    std::string cmd;
    for (const auto& a : p.argv) {
      cmd += (cmd.empty() ? "" : " ") + a;
    }
    std::printf("  %-12s %-10s restart=%-3s %s\n", p.name.c_str(), p.role.c_str(),
                p.restart ? "yes" : "no", cmd.c_str());
  }
  std::fflush(stdout);
}

/// What the live status line shows, fed by DDS callbacks.
struct LiveStatus {
  std::mutex mutex;
  double sim_time_s = 0.0;
  double rtf = 0.0;
  double e_p = NAN;
  double e_s = NAN;
  std::size_t active = 0;
  std::string controller;
  std::uint32_t flags = 0;
  std::map<std::string, std::pair<std::string, std::int64_t>> agents;  // name -> state, wall ns
  std::map<std::string, std::uint32_t> mismatches;  // name -> QoS/type mismatches reported
};

int report(const std::string& target);

int launch(const std::string& scenario_path, LaunchOptions o, const std::string& out_arg,
           bool dry_run, double restart_delay_s,
           const coop::coopctl::HostLaunchOptions& host_options = {}) {
  coop::runtime::setup_logging("coopctl", spdlog::level::info);
  coop::scenario::Scenario s;
  try {
    s = coop::scenario::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: %s\n", e.what());
    return 1;
  }
  o.scenario_path = fs::absolute(scenario_path).string();
  // Several hosts: every process is a discovery client (README "Several hosts").
  if (s.hosts_size() > 0 && o.profile.empty()) o.profile = coop::dds::kHostsProfile;
  const fs::path run_dir =
      out_arg.empty() ? fs::path("runs") / (s.name() + "-" + timestamp()) : fs::path(out_arg);
  // The recorder is a process of the plan, so that scheduling { } and placement { } can name it.
  o.recording_path = fs::absolute(run_dir / "recording.mcap").string();
  std::vector<ProcessSpec> plan;
  coop::coopctl::TeamPlacement placement;
  const auto place = [&] {
    placement =
        coop::coopctl::place_team(s, plan, host_options.local_host, host_options.discovery_servers,
                                  coop::coopctl::local_ipv4_addresses());
  };
  try {
    plan = coop::coopctl::plan_team(s, o);
    place();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: %s: %s\n", scenario_path.c_str(), e.what());
    return 1;
  }
  const double duration_s = o.duration_s >= 0.0 ? o.duration_s : s.duration_s();
  std::vector<coop::coopctl::FaultAction> faults;
  try {
    faults = coop::coopctl::fault_plan(s, plan, duration_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: %s: %s\n", scenario_path.c_str(), e.what());
    return 1;
  }
  const std::string mode = coop::coopctl::effective_time_mode(s, o);
  std::printf("scenario '%s': %d UGV(s), %d obstacle(s), %s time, %s kinematics, domain %d\n",
              s.name().c_str(), s.ugvs_size(), s.obstacles_size(), mode.c_str(),
              s.ideal_kinematics() ? "ideal" : "full", o.domain);
  if (dry_run) {
    print_plan(plan);
    if (placement.distributed()) std::printf("%s", describe_placement(placement).c_str());
  }
  if (!faults.empty()) {
    std::printf("fault schedule (%zu):\n", faults.size());
    for (const auto& f : faults) {
      char back[48] = "";
      if (f.restart_after_s) {
        std::snprintf(back, sizeof(back), ", back after %.1f s", *f.restart_after_s);
      }
      std::printf("  t %7.2f s  %-4s %-12s%s  (%s)\n", f.at_s, f.signal.c_str(), f.target.c_str(),
                  back, f.origin.c_str());
    }
    std::fflush(stdout);
  }
  if (dry_run) {
    return 0;
  }
  std::error_code ec;
  fs::create_directories(run_dir / "logs", ec);
  if (ec) {
    std::fprintf(stderr, "coopctl: cannot create %s: %s\n", run_dir.c_str(), ec.message().c_str());
    return 1;
  }
  print_plan(plan);
  std::unique_ptr<coop::coopctl::HostLaunch> hosts;
  if (placement.distributed()) {
    try {
      place();
      std::printf("%s", describe_placement(placement).c_str());
      std::fflush(stdout);
      hosts = std::make_unique<coop::coopctl::HostLaunch>(
          placement, o.bin_dir, o.scenario_path, run_dir.filename().string(), restart_delay_s, 5);
      hosts->prepare((run_dir / "logs").string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "coopctl: %s\n", e.what());
      return 1;
    }
  }
  // scheduling { }: refuse before anything starts if this machine will not give the local
  // processes their SCHED_FIFO priority or their CPUs (each would fail its start-up, and
  // restart, alone).
  for (const auto& p : plan) {
    if (placement.distributed() && !placement.is_local(p.name)) continue;  // its host checks
    const std::string why = coop::coopctl::scheduling_refusal(
        p.argv, coop::runtime::can_set_fifo_priority, coop::runtime::can_use_cpus);
    if (!why.empty()) {
      std::fprintf(stderr,
                   "coopctl: start-up failed: the scenario's scheduling { } runs %s at %s\n",
                   p.name.c_str(), why.c_str());
      return 1;
    }
  }
  {
    std::ofstream layout(run_dir / "layout.txt");
    for (const auto& p : plan) {
      for (const auto& a : p.argv) layout << a << ' ';
      layout << '\n';
    }
  }

  coop::runtime::StopFlag stop;
  coop::runtime::SignalStopper stopper(stop);
  coop::dds::route_fastdds_log_to_spdlog();
  LiveStatus live;
  std::unique_ptr<coop::dds::Participant> participant;
  try {
    participant = std::make_unique<coop::dds::Participant>(
        coop::dds::ParticipantOptions{o.domain, coop::coopctl::team_profile(s, o), "", "coopctl"});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: start-up failed: %s\n", e.what());
    return 1;
  }
  // coopctl only watches: in lockstep its readers use the reliable variants too.
  if (mode == "lockstep") participant->set_endpoint_profile_suffix("_lockstep");
  if (hosts) {
    try {
      hosts->connect(*participant);
    } catch (const std::exception& e) {
      hosts->disconnect();
      std::fprintf(stderr, "coopctl: start-up failed: %s\n", e.what());
      return 1;
    }
  }
  struct HostLink {  // the hosts' writers and readers go before the participant
    coop::coopctl::HostLaunch* hosts;
    ~HostLink() {
      if (hosts) hosts->disconnect();
    }
  } host_link{hosts.get()};
  participant->set_qos_settings(coop::scenario::qos_settings(s));  // the team's --qos
  coop::dds::Reader<coop::SimClock> clock(
      *participant, coop::dds::topics::kSimClock,
      [&](const coop::SimClock& c, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(live.mutex);
        live.sim_time_s = c.header().sim_time_s();
        live.rtf = c.real_time_factor();
      });
  coop::dds::Reader<coop::TaskStatus> task(
      *participant, coop::dds::topics::kTaskStatus,
      [&](const coop::TaskStatus& t, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(live.mutex);
        live.e_p =
            std::sqrt(t.e_p()[0] * t.e_p()[0] + t.e_p()[1] * t.e_p()[1] + t.e_p()[2] * t.e_p()[2]);
        live.e_s = t.e_s_norm_m2();
        live.active = t.ugvs().size();
        live.controller = t.controller().to_string();
        live.flags = t.flags();
      });
  coop::dds::Reader<coop::AgentStatus> agents(
      *participant, coop::dds::topics::kAgentStatus,
      [&](const coop::AgentStatus& a, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(live.mutex);
        const std::string name = a.agent().to_string();
        live.agents[name] = {std::to_string(static_cast<int>(a.state())),
                             a.header().wall_time_ns()};
        // A mismatch inside the team is said here too, once per new count: the agent's own log
        // has the line that names both ends.
        std::uint32_t& seen = live.mismatches[name];
        if (a.qos_mismatches() > seen) {
          seen = a.qos_mismatches();
          const bool ours = std::any_of(plan.begin(), plan.end(),
                                        [&](const ProcessSpec& p) { return p.name == name; });
          spdlog::error(
              "{} reports {} QoS/type mismatch(es): no data flows between those endpoints (the "
              "MISMATCH lines of its log{} name both ends)",
              name, seen,
              ours ? ", " + name + ".log in the run's logs/," : " (not of this launch)");
        }
      });

  // Team events (coop/events, recorded with the run) and fault requests from `coopctl kill`.
  coop::dds::Writer<coop::TeamEvent> events(*participant, coop::dds::topics::kTeamEvents);
  std::mutex requests_mutex;
  std::vector<coop::FaultRequest> requests;
  std::set<std::uint32_t> seen_requests;
  const std::int64_t launch_wall_ns = coop::runtime::wall_time_ns();
  coop::dds::Reader<coop::FaultRequest> request_reader(
      *participant, coop::dds::topics::kFaultRequest,
      [&](const coop::FaultRequest& r, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(requests_mutex);
        // Transient local: a coopctl kill still running from before this launch replays its
        // request; only requests sent to this launch count, once each.
        if (r.header().wall_time_ns() >= launch_wall_ns &&
            seen_requests.insert(r.request_id()).second) {
          requests.push_back(r);
        }
      });
  coop::TeamEvent event_msg;
  const auto publish_event = [&](const std::string& kind, const std::string& target,
                                 const std::string& detail) {
    double t = 0.0;
    {
      std::lock_guard<std::mutex> lock(live.mutex);
      t = live.sim_time_s;
    }
    event_msg.header().sim_time_s(t);
    event_msg.kind(kind);
    event_msg.target(target.substr(0, 32));
    event_msg.detail(detail.substr(0, 160));
    events.write(event_msg);
    if (kind == "fault" || kind == "note") {
      spdlog::warn("{} {}: {} (sim t {:.2f} s)", kind, target, detail, t);
    }
  };
  std::size_t next_fault = 0;
  const auto restart_after = [](std::optional<double> s_after) {
    return s_after ? std::optional<std::chrono::milliseconds>(
                         std::chrono::milliseconds(static_cast<long>(*s_after * 1000.0)))
                   : std::nullopt;
  };

  coop::coopctl::Supervisor sup(
      (run_dir / "logs").string(), 5,
      std::chrono::milliseconds(static_cast<long>(std::max(0.0, restart_delay_s) * 1000.0)));
  int rc = 0;
  try {
    for (const auto& p : plan) {
      if (hosts && p.role == "sim") {
        // The simulator starts last, once every other process runs, on whichever host.
        std::string why;
        if (!hosts->wait_ready(
                std::chrono::milliseconds(static_cast<long>(host_options.hosts_timeout_s * 1000.0)),
                stop, &why)) {
          throw std::runtime_error(why);
        }
      }
      if (hosts && hosts->remote(p.name)) {
        hosts->start(p);
      } else {
        sup.start(p);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: %s\n", e.what());
    if (hosts) hosts->request_stop(std::chrono::milliseconds(2000));
    sup.stop_all(std::chrono::milliseconds(2000));
    if (hosts) hosts->wait_stopped(std::chrono::milliseconds(5000));
    return 1;
  }
  // Processes on other hosts (and the discovery servers) are the HostLaunch's.
  const auto on_hosts = [&](const std::string& name) { return hosts && hosts->manages(name); };
  const auto inject = [&](const std::string& name, int sig,
                          std::optional<std::chrono::milliseconds> after, const std::string& why) {
    return on_hosts(name) ? hosts->inject(name, sig, after, why)
                          : sup.inject(name, sig, after, why);
  };
  spdlog::info("team started; logs in {}", (run_dir / "logs").string());
  const auto started = std::chrono::steady_clock::now();
  auto last_line = started;
  bool startup_checked = false;
  std::string reason;
  while (!stop.requested()) {
    stop.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(100));
    auto exits = sup.poll();
    if (hosts) {
      const auto remote = hosts->poll();
      exits.insert(exits.end(), remote.begin(), remote.end());
    }
    for (const auto& e : exits) {
      const std::string why =
          on_hosts(e.name) ? hosts->last_log_line(e.name) : sup.last_log_line(e.name);
      if (e.name == "sim" && e.code == 0) {
        spdlog::info("simulator finished the scenario: stopping the team");
        stop.request();
      } else if (!startup_checked && e.code != 0 &&
                 !(e.code == coop::dds::kExitShmStuck && e.restarted)) {
        // (A restartable agent whose shared memory got stuck is restarted on a fresh port, as
        // it would be later in the run: below.)
        reason = e.name + " failed to start (exit " + std::to_string(e.code) + "): " + why;
        rc = 1;
        stop.request();
      } else if (e.restarted) {
        spdlog::warn("{} exited with {} ({}); restarted (restart {})", e.name, e.code, why,
                     on_hosts(e.name) ? hosts->restarts(e.name) : sup.restarts(e.name));
      } else {
        spdlog::warn("{} exited with {}: {}", e.name, e.code, why);
        if (e.name == "sim") {
          reason = "the simulator failed";
          rc = 1;
          stop.request();
        }
      }
    }
    // Scheduled faults at their sim time, then requests from `coopctl kill`.
    double sim_now = 0.0;
    {
      std::lock_guard<std::mutex> lock(live.mutex);
      sim_now = live.sim_time_s;
    }
    while (next_fault < faults.size() && faults[next_fault].at_s <= sim_now) {
      const auto& f = faults[next_fault++];
      if (!inject(f.target, coop::coopctl::signal_number(f.signal),
                  restart_after(f.restart_after_s), f.origin)) {
        publish_event("note", f.target, f.origin + " fault skipped: the process is not running");
      }
    }
    std::vector<coop::FaultRequest> pending;
    {
      std::lock_guard<std::mutex> lock(requests_mutex);
      pending.swap(requests);
    }
    for (const auto& r : pending) {
      const std::string id = "request " + std::to_string(r.request_id());
      try {
        const std::string target = coop::coopctl::resolve_target(plan, r.target().to_string());
        const int sig = coop::coopctl::signal_number(r.signal().to_string());
        if (!inject(target, sig,
                    restart_after(r.restart_after_s() >= 0.0
                                      ? std::optional<double>(r.restart_after_s())
                                      : std::nullopt),
                    id + " from " + r.header().sender().to_string())) {
          publish_event("note", target, id + " refused: the process is not running");
        }
      } catch (const std::invalid_argument& e) {
        publish_event("note", r.target().to_string(), id + " refused: " + e.what());
      }
    }
    for (const auto& n : sup.take_notes()) {
      publish_event(n.kind, n.target, n.detail);
    }
    const auto now = std::chrono::steady_clock::now();
    if (!startup_checked && now - started > std::chrono::seconds(2)) {
      startup_checked = true;
    }
    if (now - last_line >= std::chrono::seconds(1)) {
      last_line = now;
      std::lock_guard<std::mutex> lock(live.mutex);
      std::printf(
          "[coopctl] t %7.2f s  rtf %5.2f  |e_p| %9.2e  |e_s| %9.2e  active %zu/%d  "
          "processes %zu/%zu  %s%s\n",
          live.sim_time_s, live.rtf, live.e_p, live.e_s, live.active, s.ugvs_size(),
          sup.running_count() + (hosts ? hosts->running_count() : 0), plan.size(),
          live.controller.c_str(), (live.flags & 1U) != 0 ? " SAFE" : "");
      std::fflush(stdout);
    }
  }
  if (hosts) hosts->request_stop(std::chrono::milliseconds(3000));
  const auto codes = sup.stop_all(std::chrono::milliseconds(3000));
  if (hosts) hosts->wait_stopped(std::chrono::milliseconds(6000));
  for (const auto& [name, code] : codes) {
    if (code != 0 && code != 128 + SIGTERM) {
      spdlog::warn("{} stopped with exit code {}", name, code);
    }
  }
  // Dead owners' segments and ports, unless another team (or any Fast DDS process) still runs
  // here: it may queue descriptors of a segment that was just killed (shm_reclaim.hpp).
  std::string why;
  if (!coop::dds::clean_dead_shm_when_alone(&why)) {
    spdlog::info("shared memory left as it is: {}", why);
  }
  if (rc != 0) {
    std::fprintf(stderr, "coopctl: %s\n", reason.c_str());
  }
  if (fs::exists(run_dir / "recording.mcap")) {
    std::fflush(stdout);
    report((run_dir).string());
  }
  std::printf("run folder: %s\n", fs::absolute(run_dir).c_str());
  return rc;
}

/// coopctl faults SCENARIO --events K --seed S [--json FILE] ...: runs the scenario with a
/// seeded fault campaign, then judges every fault from the recording.
int faults_campaign(int argc, char** argv) {
  LaunchOptions o;
  o.bin_dir = default_bin_dir();
  unsigned events = 20;
  unsigned seed = 1;
  double spacing = 8.0;
  double restart_after = 2.0;
  double start = 5.0;
  std::string targets;
  std::string signals;
  std::string json;
  std::string out;
  coop::runtime::OptionParser parser("coopctl faults SCENARIO");
  parser.add("events", "faults to inject", &events);
  parser.add("seed", "campaign seed (same seed, same faults)", &seed);
  parser.add("spacing", "minimum sim time between faults, s", &spacing);
  parser.add("start", "first fault not before this sim time, s", &start);
  parser.add("restart-after", "each victim comes back after this many s", &restart_after);
  parser.add("targets", "comma-separated targets (default: UGVs, localizer, UAV, controller)",
             &targets);
  parser.add("signals", "comma-separated signals among KILL,TERM,STOP (default KILL)", &signals);
  parser.add("json", "write the figures to this file", &json);
  parser.add("out", "run folder (default runs/<scenario>-faults-<time>)", &out);
  parser.add("time-mode", "realtime | lockstep (default: the scenario's)", &o.time_mode);
  parser.add("domain", "DDS domain", &o.domain);
  parser.add("bin-dir", "build tree with the executables", &o.bin_dir);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl faults")) {
    return *rc;
  }
  if (parser.positional().size() != 1 || events == 0 || !(spacing > 0.0)) {
    std::fprintf(stderr, "usage: coopctl faults SCENARIO --events K (> 0) --seed S ...\n");
    return 2;
  }
  coop::scenario::Scenario s;
  try {
    s = coop::scenario::load_scenario_file(parser.positional()[0]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl: %s\n", e.what());
    return 1;
  }
  auto* c = s.mutable_campaign();
  c->set_events(events);
  c->set_seed(seed);
  c->set_start_s(start);
  c->set_min_spacing_s(spacing);
  c->set_end_s(start + spacing * events);
  c->set_restart_after_s(restart_after);
  c->clear_targets();
  std::stringstream tl(targets);
  for (std::string t; std::getline(tl, t, ',');) {
    if (!t.empty()) c->add_targets(t);
  }
  c->clear_signals();
  std::stringstream sl(signals);
  for (std::string t; std::getline(sl, t, ',');) {
    if (!t.empty()) c->add_signals(t);
  }
  // Room after the last fault for its recovery.
  o.duration_s = std::max(s.duration_s(), start + spacing * (events + 1) + 10.0);
  const fs::path run_dir =
      out.empty() ? fs::path("runs") / (s.name() + "-faults-" + timestamp()) : fs::path(out);
  std::error_code ec;
  fs::create_directories(run_dir, ec);
  std::string text;
  google::protobuf::TextFormat::PrintToString(s, &text);
  const std::string scenario_path = (run_dir / "scenario.txtpb").string();
  {
    std::ofstream f(scenario_path);
    f << "# " << parser.positional()[0] << " with a fault campaign (coopctl faults)\n" << text;
    if (!f) {
      std::fprintf(stderr, "coopctl faults: cannot write %s\n", scenario_path.c_str());
      return 1;
    }
  }
  const int rc = launch(scenario_path, o, run_dir.string(), false, 1.0);
  if (rc != 0) {
    return rc;
  }
  coop::coopctl::CampaignOutcome outcome;
  try {
    outcome = coop::coopctl::analyze_campaign((run_dir / "recording.mcap").string());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl faults: %s: %s\n", (run_dir / "recording.mcap").c_str(),
                 e.what());
    return 1;
  }
  for (const auto& w : outcome.warnings) spdlog::warn("{}", w);
  std::printf("\nfault campaign: %u event(s), seed %u, %s\n%s", events, seed,
              fs::absolute(run_dir).c_str(), coop::coopctl::campaign_table(outcome).c_str());
  if (!json.empty()) {
    std::ofstream f(json);
    f << coop::coopctl::campaign_json(outcome);
    if (!f) {
      std::fprintf(stderr, "coopctl faults: cannot write %s\n", json.c_str());
      return 1;
    }
  }
  bool met = outcome.collisions == 0 && outcome.lost_records == 0;
  for (const auto& f : outcome.faults) met = met && f.detected && f.recovered;
  if (!met) {
    std::printf(
        "campaign targets missed (every fault detected and recovered, no collision, no "
        "lost record)\n");
    return 4;
  }
  return 0;
}

int report(const std::string& target) {
  coop::runtime::setup_logging("coopctl", spdlog::level::info);
  const fs::path in =
      fs::is_directory(target) ? fs::path(target) / "recording.mcap" : fs::path(target);
  const fs::path out = (fs::is_directory(target) ? fs::path(target) : in.parent_path()) / "report";
  coop::coopctl::RunSeries run;
  try {
    run = coop::coopctl::load_run(in.string());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl report: %s: %s\n", in.c_str(), e.what());
    return 1;
  }
  for (const auto& w : run.warnings) {
    spdlog::warn("{}", w);
  }
  const auto summary = coop::coopctl::summarize(run);
  const auto files = coop::coopctl::write_report(run, summary, out.string());
  std::printf("%llu records, %zu task cycles, %zu ground-truth samples%s\n",
              static_cast<unsigned long long>(run.records), run.task.size(), run.truth.size(),
              run.truncated ? " (unfinished recording: truncated tail skipped)" : "");
  std::printf(
      "|e_p| %.3g -> %.3g, |e_s| %.3g -> %.3g, OA windows %d, max |e_p| in OA %.3g, "
      "max |e_s| in OA %.3g, e_s recovery %.2f s, min clearance %.3f m\n",
      summary.ep_norm_initial(), summary.ep_norm_final(), summary.es_norm_initial(),
      summary.es_norm_final(), summary.oa_windows_size(), summary.ep_norm_max_during_oa(),
      summary.es_norm_max_during_oa(), summary.es_recovery_time_s(),
      summary.min_obstacle_clearance_m());
  std::printf("report: %s (%zu files)\n", fs::absolute(out).c_str(), files.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    return usage(2);
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    return usage(0);
  }
  if (cmd == "topic") {
    if (argc >= 3 && std::string(argv[2]) == "list") {
      return topic_list();
    }
    if (argc >= 3 && (std::string(argv[2]) == "echo" || std::string(argv[2]) == "hz" ||
                      std::string(argv[2]) == "info")) {
      return topic_tool(argv[2], argc - 2, argv + 2);
    }
    return usage(2);
  }
  if (cmd == "mission") {
    return coop::coopctl::mission_command(argc - 1, argv + 1);
  }
  if (cmd == "export") {
    return export_csv(argc - 1, argv + 1);
  }
  if (cmd == "compare") {
    return compare(argc - 1, argv + 1);
  }
  if (cmd == "kill") {
    return coop::coopctl::kill_command(argc - 1, argv + 1);
  }
  if (cmd == "host") {
    return coop::coopctl::host_command(argc - 1, argv + 1);
  }
  if (cmd == "faults") {
    return faults_campaign(argc - 1, argv + 1);
  }
  if (cmd == "latency") {
    return coop::coopctl::latency_command(argc - 1, argv + 1);
  }
  if (cmd == "bench") {
    return coop::coopctl::bench_command(argc - 1, argv + 1);
  }
  if (cmd == "discovery-probe") {
    return coop::coopctl::discovery_probe_command(argc - 1, argv + 1);
  }
  if (cmd == "scale") {
    return coop::coopctl::scale_command(argc - 1, argv + 1);
  }
  if (cmd == "sweep") {
    return coop::coopctl::sweep_command(argc - 1, argv + 1);
  }
  if (cmd == "report") {
    if (argc != 3) {
      return usage(2);
    }
    return report(argv[2]);
  }
  if (cmd == "launch" || cmd == "plan") {
    LaunchOptions o;
    o.bin_dir = default_bin_dir();
    std::string out;
    coop::runtime::OptionParser parser("coopctl " + cmd);
    parser.add("time-mode", "realtime | lockstep (default: the scenario's)", &o.time_mode);
    parser.add("duration", "sim seconds (default: the scenario's)", &o.duration_s);
    parser.add("out", "run folder (default runs/<scenario>-<time>)", &out);
    parser.add("domain", "DDS domain", &o.domain);
    parser.add("profile", "participant profile", &o.profile);
    parser.add("log-level", "agents' log level", &o.log_level);
    parser.add("bin-dir", "build tree with the executables", &o.bin_dir);
    double restart_delay_s = 1.0;
    parser.add("restart-delay", "wait before restarting a role that died, s", &restart_delay_s);
    coop::coopctl::HostLaunchOptions hosts;
    parser.add("host", "several hosts: this machine's name in the scenario (default: by address)",
               &hosts.local_host);
    parser.add("discovery-servers",
               "several hosts: running discovery servers A:P;B:P (default: "
               "start the scenario's)",
               &hosts.discovery_servers);
    parser.add("hosts-timeout", "several hosts: wait this long for the host daemons, s",
               &hosts.hosts_timeout_s);
    if (const auto rc = parser.parse_or_exit(argc - 1, argv + 1, "coopctl")) {
      return *rc;
    }
    if (parser.positional().size() != 1) {
      std::fprintf(stderr, "coopctl %s: exactly one SCENARIO file expected\n", cmd.c_str());
      return 2;
    }
    return launch(parser.positional()[0], o, out, cmd == "plan", restart_delay_s, hosts);
  }
  std::fprintf(stderr, "coopctl: unknown command '%s'\n", cmd.c_str());
  return usage(2);
}
