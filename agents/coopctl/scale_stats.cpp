#include "scale_stats.hpp"

#include "latency_stats.hpp"

#include <dirent.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "coop/scenario/scenario.hpp"
#include "sweep.hpp"

namespace coop::coopctl::scale {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return {};
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> numeric_entries(const std::string& dir) {
  std::vector<std::string> out;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) {
    return out;
  }
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (!name.empty() && std::all_of(name.begin(), name.end(), ::isdigit)) {
      out.push_back(name);
    }
  }
  ::closedir(d);
  std::sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return out;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

using latency::json_number;
using latency::json_string;

}  // namespace

// --------------------------------------------------------------------------------------- /proc

std::optional<ProcStat> parse_proc_stat(std::string_view text) {
  // pid (comm) state ppid ... : comm is everything between the first '(' and the last ')'.
  const auto open = text.find('(');
  const auto close = text.rfind(')');
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) {
    return std::nullopt;
  }
  ProcStat s;
  try {
    s.pid = static_cast<pid_t>(std::stol(std::string(text.substr(0, open))));
  } catch (const std::exception&) {
    return std::nullopt;
  }
  s.comm = std::string(text.substr(open + 1, close - open - 1));
  std::istringstream rest{std::string(text.substr(close + 1))};
  std::vector<std::string> f;  // f[0] = field 3 (state)
  for (std::string item; rest >> item;) {
    f.push_back(item);
  }
  // Fields (1-based, man 5 proc): 4 ppid, 14 utime, 15 stime, 20 num_threads, 22 starttime.
  if (f.size() < 20) {
    return std::nullopt;
  }
  try {
    s.ppid = static_cast<pid_t>(std::stol(f[1]));
    s.utime_ticks = std::stoull(f[11]);
    s.stime_ticks = std::stoull(f[12]);
    s.threads = std::stol(f[17]);
    s.start_ticks = std::stoull(f[19]);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return s;
}

ProcMemory parse_smaps_rollup(std::string_view text) {
  ProcMemory m;
  std::istringstream in{std::string(text)};
  for (std::string line; std::getline(in, line);) {
    double* target = nullptr;
    std::size_t skip = 0;
    if (line.rfind("Pss:", 0) == 0) {
      target = &m.pss_kb;
      skip = 4;
    } else if (line.rfind("Rss:", 0) == 0) {
      target = &m.rss_kb;
      skip = 4;
    }
    if (target != nullptr) {
      try {
        *target = std::stod(line.substr(skip));
      } catch (const std::exception&) {
        *target = -1.0;
      }
    }
  }
  return m;
}

std::string agent_name(const std::vector<std::string>& argv) {
  for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
    if (argv[i] == "--name") {
      return argv[i + 1];
    }
  }
  for (const std::string& a : argv) {
    if (a.rfind("--name=", 0) == 0) {
      return a.substr(7);
    }
  }
  if (argv.empty()) {
    return {};
  }
  const auto slash = argv[0].rfind('/');
  return slash == std::string::npos ? argv[0] : argv[0].substr(slash + 1);
}

std::vector<pid_t> descendants(pid_t root, const std::vector<std::pair<pid_t, pid_t>>& pid_ppid) {
  std::set<pid_t> found;
  std::vector<pid_t> frontier = {root};
  while (!frontier.empty()) {
    const pid_t parent = frontier.back();
    frontier.pop_back();
    for (const auto& [pid, ppid] : pid_ppid) {
      if (ppid == parent && pid != root && found.insert(pid).second) {
        frontier.push_back(pid);
      }
    }
  }
  return {found.begin(), found.end()};
}

std::optional<ProcStat> read_proc_stat(pid_t pid) {
  const std::string text = slurp("/proc/" + std::to_string(pid) + "/stat");
  return text.empty() ? std::nullopt : parse_proc_stat(text);
}

ProcMemory read_proc_memory(pid_t pid) {
  return parse_smaps_rollup(slurp("/proc/" + std::to_string(pid) + "/smaps_rollup"));
}

int count_threads(pid_t pid) {
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) {
    return -1;
  }
  ::closedir(d);
  return static_cast<int>(numeric_entries(dir).size());
}

std::vector<std::string> thread_names(pid_t pid) {
  std::vector<std::string> out;
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  for (const std::string& tid : numeric_entries(dir)) {
    std::string name = slurp(dir + "/" + tid + "/comm");
    while (!name.empty() && (name.back() == '\n' || name.back() == '\r')) {
      name.pop_back();
    }
    out.push_back(name);
  }
  return out;
}

std::vector<std::string> read_cmdline(pid_t pid) {
  const std::string text = slurp("/proc/" + std::to_string(pid) + "/cmdline");
  std::vector<std::string> out;
  std::string item;
  for (const char c : text) {
    if (c == '\0') {
      out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  if (!item.empty()) {
    out.push_back(item);
  }
  return out;
}

std::vector<std::pair<pid_t, pid_t>> list_processes() {
  std::vector<std::pair<pid_t, pid_t>> out;
  for (const std::string& pid : numeric_entries("/proc")) {
    if (const auto s = read_proc_stat(static_cast<pid_t>(std::stol(pid)))) {
      out.emplace_back(s->pid, s->ppid);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------- discovery

std::map<std::string, ExpectedMatches> expected_matches(const std::vector<Endpoint>& endpoints) {
  std::map<std::string, ExpectedMatches> out;
  std::map<std::string, std::vector<const Endpoint*>> by_topic;
  std::set<std::string> seen;
  for (const Endpoint& e : endpoints) {
    if (!seen.insert(e.guid).second) {
      continue;  // announced twice (e.g. a QoS change)
    }
    by_topic[e.topic].push_back(&e);
    auto& m = out[e.participant];
    (e.writer ? m.writers : m.readers) += 1;
  }
  for (const auto& [topic, list] : by_topic) {
    for (const Endpoint* w : list) {
      if (!w->writer) {
        continue;
      }
      for (const Endpoint* r : list) {
        if (r->writer || r->type != w->type) {
          continue;
        }
        if (compatible(w->qos, r->qos)) {
          ++out[w->participant].matched_readers;
          ++out[r->participant].matched_writers;
        } else {
          ++out[w->participant].incompatible;
          ++out[r->participant].incompatible;
        }
      }
    }
  }
  return out;
}

DiscoveryFigures discovery(const std::map<std::string, ExpectedMatches>& expected,
                           std::vector<StatusSample> samples, std::int64_t start_ns) {
  std::stable_sort(
      samples.begin(), samples.end(),
      [](const StatusSample& a, const StatusSample& b) { return a.wall_ns < b.wall_ns; });
  DiscoveryFigures f;
  f.complete = !expected.empty();
  for (const auto& [agent, want] : expected) {
    AgentDiscovery a;
    a.agent = agent;
    a.expected = want;
    bool in_run = false;  // the current run of samples equal to the expectation
    for (const StatusSample& s : samples) {
      if (s.agent != agent) {
        continue;
      }
      a.reported = true;
      a.last = s;
      const bool equal = s.writers == want.writers && s.readers == want.readers &&
                         s.matched_readers == want.matched_readers &&
                         s.matched_writers == want.matched_writers;
      if (equal && !in_run) {
        a.complete_ns = s.wall_ns;
      }
      in_run = equal;
    }
    a.complete = in_run;
    if (a.complete) {
      a.complete_s = static_cast<double>(a.complete_ns - start_ns) * 1e-9;
      if (a.complete_s >= f.time_s) {
        f.time_s = a.complete_s;
        f.last_agent = agent;
      }
    } else {
      f.complete = false;
    }
    f.agents.push_back(a);
  }
  return f;
}

// ------------------------------------------------------------------------------------- streams

std::optional<double> nominal_rate_hz(const std::string& topic, const scenario::Scenario& s) {
  const auto& r = s.rates();
  const bool ideal = s.ideal_kinematics();
  const double camera = r.has_camera_hz() ? r.camera_hz() : 30.0;
  // The simulator's defaults (sim/include/coop/sim/sensors.hpp), overridden by the scenario.
  if (topic == "coop/sim/clock") {
    const double tick = r.has_tick_hz() ? r.tick_hz() : 100.0;
    const bool realtime = s.time_mode() != scenario::LOCKSTEP;
    return realtime && r.has_clock_hz() ? std::min(r.clock_hz(), tick) : tick;
  }
  if (topic == "coop/sim/ground_truth")
    return r.has_ground_truth_hz() ? r.ground_truth_hz() : 100.0;
  if (topic == "coop/uav/imu") return r.has_imu_hz() ? r.imu_hz() : 200.0;
  if (topic == "coop/uav/altimeter") return r.has_altimeter_hz() ? r.altimeter_hz() : 50.0;
  if (topic == "coop/uav/velocity") return r.has_velocity_hz() ? r.velocity_hz() : 50.0;
  if (topic == "coop/uav/camera") return camera;
  if (topic == "coop/ugv/encoders") return r.has_encoder_hz() ? r.encoder_hz() : 100.0;
  if (topic == "coop/ugv/scan") return r.has_laser_hz() ? r.laser_hz() : 10.0;
  // The localizer publishes one estimate per camera frame; the controller runs once per
  // estimate unless the scenario sets controller_hz (coop_controller's loop looks at that rate).
  if (topic == "coop/localizer/estimates") return camera;
  if (topic == "coop/controller/status" || topic == "coop/uav/velocity_cmd" ||
      topic == "coop/ugv/velocity_cmd") {
    return camera;
  }
  // The robot agents' loops: UGV 100 Hz, UAV 250 Hz (100 Hz in ideal kinematics); the weighting
  // broadcaster 100 Hz.
  if (topic == "coop/ugv/odometry") return r.has_encoder_hz() ? r.encoder_hz() : 100.0;
  if (topic == "coop/ugv/oa") return r.has_oa_hz() ? std::min(r.oa_hz(), 100.0) : 100.0;
  if (topic == "coop/weighting/gain") return 100.0;
  if (topic == "coop/uav/rotor_cmd") return ideal ? std::nullopt : std::optional<double>(250.0);
  if (topic == "coop/ugv/wheel_cmd") return ideal ? std::nullopt : std::optional<double>(100.0);
  if (topic == "coop/sim/uav_velocity") return ideal ? std::optional<double>(100.0) : std::nullopt;
  if (topic == "coop/sim/ugv_velocity") return ideal ? std::optional<double>(100.0) : std::nullopt;
  if (topic == "coop/status") return 2.0;
  return std::nullopt;
}

// ------------------------------------------------------------------------------------ scenario

scenario::Scenario scale_scenario(const scenario::Scenario& base, int n) {
  if (n < 1 || n > scenario::kMaxUgvs) {
    throw std::invalid_argument("team size " + std::to_string(n) + " is outside 1.." +
                                std::to_string(scenario::kMaxUgvs));
  }
  scenario::Scenario s = base;
  sweep::set_team_size(s, n);  // coopctl sweep's placement: the same team geometry, scaled
  s.set_name(base.name() + "_n" + std::to_string(n));
  s.set_description(base.description() + " (" + std::to_string(n) + " UGVs, coopctl scale)");
  s.set_time_mode(scenario::REALTIME);
  s.clear_faults();
  s.clear_campaign();
  return s;
}

// ------------------------------------------------------------------------------------- figures

std::vector<RoleFigures> summarize_roles(const std::vector<ProcessFigures>& processes,
                                         double window_s) {
  std::vector<RoleFigures> out;
  for (const ProcessFigures& p : processes) {
    if (!p.read) {
      continue;
    }
    auto it = std::find_if(out.begin(), out.end(),
                           [&](const RoleFigures& r) { return r.role == p.role; });
    if (it == out.end()) {
      RoleFigures r;
      r.role = p.role;
      r.threads_min = p.threads;
      r.threads_max = p.threads;
      out.push_back(r);
      it = out.end() - 1;
    }
    const double n = it->processes;
    it->pss_mb_mean = (it->pss_mb_mean * n + p.pss_mb) / (n + 1);
    it->pss_mb_max = std::max(it->pss_mb_max, p.pss_mb);
    it->threads_min = std::min(it->threads_min, p.threads);
    it->threads_max = std::max(it->threads_max, p.threads);
    const double pct = window_s > 0.0 ? 100.0 * p.cpu_s / window_s : 0.0;
    it->cpu_pct_mean = (it->cpu_pct_mean * n + pct) / (n + 1);
    it->processes += 1;
  }
  return out;
}

StreamCheck check_stream(const std::string& topic, double nominal_hz,
                         std::uint64_t expected_streams, const std::vector<double>& stream_rates_hz,
                         std::uint64_t samples, std::uint64_t lost) {
  StreamCheck c;
  c.topic = topic;
  c.nominal_hz = nominal_hz;
  c.expected_streams = expected_streams;
  c.streams = stream_rates_hz.size();
  c.samples = samples;
  c.lost = lost;
  if (!stream_rates_hz.empty()) {
    c.min_rate_hz = *std::min_element(stream_rates_hz.begin(), stream_rates_hz.end());
    double sum = 0.0;
    for (const double r : stream_rates_hz) {
      sum += r;
    }
    c.mean_rate_hz = sum / static_cast<double>(stream_rates_hz.size());
  }
  c.holds = c.streams >= expected_streams && !stream_rates_hz.empty() &&
            c.min_rate_hz >= 0.9 * nominal_hz && lost == 0;
  return c;
}

std::string format_table(const std::vector<ScaleRun>& runs) {
  std::ostringstream out;
  out << "   N discovery procs agents | matched in (after last start) last agent   | PSS MB "
         "agent mean/max | threads min/max | CPU team / all | streams held  lost | chain "
         "p50/p99 us at the sim\n";
  for (const ScaleRun& r : runs) {
    double pss_sum = 0.0;
    double pss_max = 0.0;
    int agents = 0;
    int th_min = 1 << 30;
    int th_max = 0;
    for (const ProcessFigures& p : r.process_figures) {
      if (!p.read || p.role == "launcher") {
        continue;
      }
      ++agents;
      pss_sum += p.pss_mb;
      pss_max = std::max(pss_max, p.pss_mb);
      th_min = std::min(th_min, p.threads);
      th_max = std::max(th_max, p.threads);
    }
    if (agents == 0) {
      th_min = 0;
    }
    int held = 0;
    for (const StreamCheck& s : r.streams) {
      held += s.holds ? 1 : 0;
    }
    char line[400];
    std::snprintf(
        line, sizeof(line),
        "%4d %-9s %5d %3d/%-3d| %s %s  %-12s | %8.2f / %6.2f   | %6d / %-6d | %5.1f / %5.1f %% | "
        "%3d/%-3d %6llu | %s\n",
        r.ugvs, r.discovery_mode.c_str(), r.processes, r.agents_found, r.expected_agents,
        r.discovery.complete ? fmt("%7.3f s", r.discovery.time_s).c_str() : "    -    ",
        r.discovery.complete ? fmt("(%6.3f s)", r.discovery.time_s - r.last_start_s).c_str()
                             : "          ",
        r.discovery.complete ? r.discovery.last_agent.c_str() : "(not all matched)",
        agents > 0 ? pss_sum / agents : 0.0, pss_max, th_min, th_max, r.cpu_team_pct, r.cpu_all_pct,
        held, static_cast<int>(r.streams.size()), static_cast<unsigned long long>(r.lost),
        (r.sim_chain_samples > 0
             ? fmt("%.0f", r.sim_chain_p50_us) + " / " + fmt("%.0f", r.sim_chain_p99_us)
         : r.tap_chain_samples > 0
             ? fmt("%.0f", r.tap_chain_p50_us) + " / " + fmt("%.0f", r.tap_chain_p99_us) + " (tap)"
             : std::string("-"))
            .c_str());
    out << line;
  }
  for (const ScaleRun& r : runs) {
    out << "\nN = " << r.ugvs << " (" << r.discovery_mode << " discovery), window "
        << fmt("%.1f", r.window_s) << " s, load " << fmt("%.2f", r.load_before) << " -> "
        << fmt("%.2f", r.load_after) << ", " << r.cores << " cores\n";
    if (r.tap_chain_samples > 0 || r.chain_samples > 0) {
      out << "  chain camera -> " << r.chain_topic << " (first derived, per robot): tap p50 "
          << fmt("%.0f", r.tap_chain_p50_us) << " us p99 " << fmt("%.0f", r.tap_chain_p99_us)
          << " us (" << r.tap_chain_samples << "); recorder p50 " << fmt("%.0f", r.chain_p50_us)
          << " us p99 " << fmt("%.0f", r.chain_p99_us) << " us (" << r.chain_samples << ")\n";
    }
    if (r.sim_chain_samples > 0) {
      out << "  chain camera -> UGV command received by the simulator (first derived, per robot, "
             "whole run): p50 "
          << fmt("%.0f", r.sim_chain_p50_us) << " us p99 " << fmt("%.0f", r.sim_chain_p99_us)
          << " us (" << r.sim_chain_samples << ")\n";
    }
    out << "  rates and losses over the steady window: " << r.lost
        << " sample(s) lost; over the whole recording (start-up and stop included) "
        << r.lost_whole_run << "\n";
    out << "  role         procs  PSS MB mean   max  threads  CPU % of a core (mean)\n";
    for (const RoleFigures& f : r.roles) {
      char line[200];
      std::snprintf(line, sizeof(line), "  %-12s %5d %11.2f %5.2f  %3d..%-3d %8.2f\n",
                    f.role.c_str(), f.processes, f.pss_mb_mean, f.pss_mb_max, f.threads_min,
                    f.threads_max, f.cpu_pct_mean);
      out << line;
    }
    bool header = false;
    for (const StreamCheck& s : r.streams) {
      if (s.holds) {
        continue;
      }
      if (!header) {
        out << "  streams below 90 % of nominal, missing or lossy:\n";
        header = true;
      }
      char line[240];
      std::snprintf(line, sizeof(line),
                    "    %-26s nominal %7.1f Hz  min %7.1f  mean %7.1f  streams %llu/%llu  lost "
                    "%llu\n",
                    s.topic.c_str(), s.nominal_hz, s.min_rate_hz, s.mean_rate_hz,
                    static_cast<unsigned long long>(s.streams),
                    static_cast<unsigned long long>(s.expected_streams),
                    static_cast<unsigned long long>(s.lost));
      out << line;
    }
    if (!r.discovery.complete) {
      for (const AgentDiscovery& a : r.discovery.agents) {
        if (a.complete) {
          continue;
        }
        out << "  not matched: " << a.agent << (a.reported ? "" : " (no status)") << ": reported "
            << a.last.matched_readers << "+" << a.last.matched_writers << " matches, expected "
            << a.expected.matched_readers << "+" << a.expected.matched_writers << "\n";
      }
    }
    for (const std::string& n : r.notes) {
      out << "  note: " << n << "\n";
    }
  }
  return out.str();
}

std::string to_json(const std::vector<ScaleRun>& runs, const std::string& machine) {
  std::ostringstream out;
  out << "{\n  \"machine\": " << json_string(machine) << ",\n  \"runs\": [";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const ScaleRun& r = runs[i];
    out << (i == 0 ? "\n" : ",\n") << "    {\"ugvs\": " << r.ugvs
        << ", \"discovery_mode\": " << json_string(r.discovery_mode)
        << ", \"scenario\": " << json_string(r.scenario)
        << ", \"run_dir\": " << json_string(r.run_dir) << ", \"processes\": " << r.processes
        << ", \"expected_agents\": " << r.expected_agents
        << ", \"agents_found\": " << r.agents_found
        << ",\n     \"discovery\": {\"complete\": " << (r.discovery.complete ? "true" : "false")
        << ", \"time_s\": " << json_number(r.discovery.time_s)
        << ", \"last_agent\": " << json_string(r.discovery.last_agent)
        << ", \"last_start_s\": " << json_number(r.last_start_s)
        << ", \"after_last_start_s\": " << json_number(r.discovery.time_s - r.last_start_s)
        << ", \"agents\": [";
    for (std::size_t k = 0; k < r.discovery.agents.size(); ++k) {
      const AgentDiscovery& a = r.discovery.agents[k];
      out << (k == 0 ? "" : ", ") << "{\"agent\": " << json_string(a.agent)
          << ", \"reported\": " << (a.reported ? "true" : "false")
          << ", \"complete\": " << (a.complete ? "true" : "false")
          << ", \"complete_s\": " << json_number(a.complete_s)
          << ", \"writers\": " << a.expected.writers << ", \"readers\": " << a.expected.readers
          << ", \"expected_matched_readers\": " << a.expected.matched_readers
          << ", \"expected_matched_writers\": " << a.expected.matched_writers
          << ", \"matched_readers\": " << a.last.matched_readers
          << ", \"matched_writers\": " << a.last.matched_writers
          << ", \"incompatible\": " << a.expected.incompatible << "}";
    }
    out << "]},\n     \"window_s\": " << json_number(r.window_s) << ", \"cores\": " << r.cores
        << ", \"load_before\": " << json_number(r.load_before)
        << ", \"load_after\": " << json_number(r.load_after)
        << ", \"cpu_team_pct\": " << json_number(r.cpu_team_pct)
        << ", \"cpu_all_pct\": " << json_number(r.cpu_all_pct) << ",\n     \"process_list\": [";
    for (std::size_t k = 0; k < r.process_figures.size(); ++k) {
      const ProcessFigures& p = r.process_figures[k];
      out << (k == 0 ? "\n       " : ",\n       ") << "{\"name\": " << json_string(p.name)
          << ", \"role\": " << json_string(p.role) << ", \"pid\": " << p.pid
          << ", \"read\": " << (p.read ? "true" : "false")
          << ", \"pss_mb\": " << json_number(p.pss_mb) << ", \"rss_mb\": " << json_number(p.rss_mb)
          << ", \"threads\": " << p.threads << ", \"cpu_s\": " << json_number(p.cpu_s)
          << ", \"start_s\": " << json_number(p.start_s) << "}";
    }
    out << "],\n     \"roles\": [";
    for (std::size_t k = 0; k < r.roles.size(); ++k) {
      const RoleFigures& f = r.roles[k];
      out << (k == 0 ? "" : ", ") << "{\"role\": " << json_string(f.role)
          << ", \"processes\": " << f.processes
          << ", \"pss_mb_mean\": " << json_number(f.pss_mb_mean)
          << ", \"pss_mb_max\": " << json_number(f.pss_mb_max)
          << ", \"threads_min\": " << f.threads_min << ", \"threads_max\": " << f.threads_max
          << ", \"cpu_pct_mean\": " << json_number(f.cpu_pct_mean) << "}";
    }
    out << "],\n     \"rates_hold\": " << (r.rates_hold ? "true" : "false")
        << ", \"lost\": " << r.lost << ", \"lost_whole_run\": " << r.lost_whole_run
        << ", \"streams\": [";
    for (std::size_t k = 0; k < r.streams.size(); ++k) {
      const StreamCheck& s = r.streams[k];
      out << (k == 0 ? "\n       " : ",\n       ") << "{\"topic\": " << json_string(s.topic)
          << ", \"nominal_hz\": " << json_number(s.nominal_hz) << ", \"streams\": " << s.streams
          << ", \"expected_streams\": " << s.expected_streams
          << ", \"min_rate_hz\": " << json_number(s.min_rate_hz)
          << ", \"mean_rate_hz\": " << json_number(s.mean_rate_hz) << ", \"samples\": " << s.samples
          << ", \"lost\": " << s.lost << ", \"holds\": " << (s.holds ? "true" : "false") << "}";
    }
    out << "],\n     \"chain\": {\"topic\": " << json_string(r.chain_topic)
        << ", \"samples\": " << r.chain_samples << ", \"p50_us\": " << json_number(r.chain_p50_us)
        << ", \"p99_us\": " << json_number(r.chain_p99_us)
        << ", \"tap_samples\": " << r.tap_chain_samples
        << ", \"tap_p50_us\": " << json_number(r.tap_chain_p50_us)
        << ", \"tap_p99_us\": " << json_number(r.tap_chain_p99_us)
        << ", \"sim_samples\": " << r.sim_chain_samples
        << ", \"sim_p50_us\": " << json_number(r.sim_chain_p50_us)
        << ", \"sim_p99_us\": " << json_number(r.sim_chain_p99_us) << "},\n     \"notes\": [";
    for (std::size_t k = 0; k < r.notes.size(); ++k) {
      out << (k == 0 ? "" : ", ") << json_string(r.notes[k]);
    }
    out << "]}";
  }
  out << "\n  ]\n}\n";
  return out.str();
}

std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || v < 1 || v > 64) {
      throw std::invalid_argument("'" + item + "' is not a team size in 1..64");
    }
    out.push_back(v);
  }
  if (out.empty()) {
    throw std::invalid_argument("no team size given");
  }
  return out;
}

bool parse_sim_chain(const std::string& log_text, std::uint64_t& samples, double& p50_us,
                     double& p99_us) {
  const std::string key = "chain camera -> UGV command received by the simulator";
  const std::size_t at = log_text.rfind(key);
  if (at == std::string::npos) {
    return false;
  }
  const std::size_t end = log_text.find('\n', at);
  const std::string line = log_text.substr(at, end == std::string::npos ? end : end - at);
  const std::size_t n = line.find(": n ");
  unsigned long long count = 0;
  double p50 = 0.0;
  double p90 = 0.0;
  double p99 = 0.0;
  if (n == std::string::npos || std::sscanf(line.c_str() + n, ": n %llu p50 %lf p90 %lf p99 %lf",
                                            &count, &p50, &p90, &p99) != 4) {
    return false;
  }
  samples = count;
  p50_us = p50;
  p99_us = p99;
  return true;
}

}  // namespace coop::coopctl::scale
