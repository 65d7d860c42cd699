// `coopctl discovery-probe`: the floor under a team's discovery time. P bare processes, each one
// coop participant (the team's profile) with one writer and one reader of coop/sim/clock, all
// started at once like a team; each reports when its writer and its reader have matched every
// process's reader and writer. Simple discovery, or a Fast DDS discovery server on 127.0.0.1.
#include "discovery_probe.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "bench.hpp"
#include "coop/dds/match_watch.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "latency_stats.hpp"
#include "local_discovery_server.hpp"
#include "scale_stats.hpp"
#include "supervisor.hpp"

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;

constexpr const char* kResultTag = "PROBE ";

/// One probe process: matched every peer (writer and reader) after `matched_s` (wall clock, from
/// the parent's start stamp), or not within the timeout.
int run_child(int domain, const std::string& profile, int expect, std::int64_t t0_ns,
              double timeout_s, int index) {
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop, runtime::SignalStopper::Mode::kHandler);
  dds::Participant participant(
      dds::ParticipantOptions{domain, profile, "", "probe_" + std::to_string(index)});
  stopper.arm_here();
  dds::Writer<coop::SimClock> writer(participant, dds::topics::kSimClock);
  dds::Reader<coop::SimClock> reader(participant, dds::topics::kSimClock);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0));
  const auto want = static_cast<std::uint32_t>(expect);
  dds::MatchCounts c;
  while (!stop.requested() && std::chrono::steady_clock::now() < deadline) {
    c = dds::count_matches(participant);
    if (c.matched_readers >= want && c.matched_writers >= want) {
      std::printf("%smatched_s=%.4f\n", kResultTag,
                  static_cast<double>(runtime::wall_time_ns() - t0_ns) * 1e-9);
      std::fflush(stdout);
      stop.wait();  // stay until every probe is done: a leaving peer is discovery work too
      return 0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::printf("%stimeout matched_readers=%u matched_writers=%u\n", kResultTag, c.matched_readers,
              c.matched_writers);
  std::fflush(stdout);
  stop.wait_until(std::chrono::steady_clock::now() + std::chrono::seconds(5));
  return 3;
}

/// The probe's result line in a child's log: the match time, -1 on a timeout, nullopt if none yet.
std::optional<double> result_of(const std::string& log_path) {
  std::ifstream in(log_path);
  for (std::string line; std::getline(in, line);) {
    const auto at = line.find(kResultTag);
    if (at == std::string::npos) continue;
    const std::string rest = line.substr(at + std::string(kResultTag).size());
    if (rest.rfind("matched_s=", 0) == 0) {
      return std::strtod(rest.c_str() + 10, nullptr);
    }
    return -1.0;
  }
  return std::nullopt;
}

}  // namespace

int discovery_probe_command(int argc, char** argv) {
  runtime::setup_logging("coopctl", spdlog::level::info);
  int processes = 38;
  int domain = -1;
  std::string profile;
  bool server = false;
  double timeout_s = 20.0;
  std::string json_path;
  bool child = false;
  int expect = 0;
  std::string t0_ns;
  int index = 0;
  runtime::OptionParser parser(
      "coopctl discovery-probe",
      "The floor under a team's discovery time: P bare processes (one participant, one writer and "
      "one reader each) started at once; when every one has matched all the others.");
  parser.add("processes", "how many probe processes (2..119)", &processes);
  parser.add("profile", "participant profile (default: coop's)", &profile);
  parser.add_flag("server", "through a Fast DDS discovery server on 127.0.0.1", &server);
  parser.add("timeout", "longest wait for the matches, s", &timeout_s);
  parser.add("domain", "DDS domain (-1: 200 + pid % 31)", &domain);
  parser.add("json", "also write the figures to this JSON file", &json_path);
  parser.add_flag("child", "internal: be one probe process", &child);
  parser.add("expect", "internal: matches to wait for", &expect);
  parser.add("t0-ns", "internal: the parent's start, wall ns", &t0_ns);
  parser.add("index", "internal: the probe's number", &index);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl discovery-probe")) {
    return *rc;
  }
  if (!parser.positional().empty() || processes < 2 || processes > 119 || timeout_s <= 0.0) {
    std::fprintf(stderr,
                 "coopctl discovery-probe: error: --processes must be 2..119 and --timeout > 0, "
                 "no positional arguments\n");
    return 2;
  }
  if (profile.empty()) profile = server ? dds::kHostsProfile : dds::default_profile();
  // At most 230: with domain 232 the ports of participant ids above ~60 pass 65535.
  if (domain < 0) domain = 200 + static_cast<int>(getpid() % 31);
  if (child) {
    dds::route_fastdds_log_to_spdlog();
    try {
      return run_child(domain, profile, expect, std::stoll(t0_ns), timeout_s, index);
    } catch (const std::exception& e) {
      spdlog::error("discovery probe {}: {}", index, e.what());
      return 1;
    }
  }

  std::string network;
  if (const std::string why = isolate_network(&network); !why.empty()) {
    spdlog::error("coopctl discovery-probe: refusing to run: {}", why);
    return 1;
  }
  char dir_template[] = "/tmp/coop-discovery-probe-XXXXXX";
  if (mkdtemp(dir_template) == nullptr) {
    spdlog::error("coopctl discovery-probe: cannot make a folder in /tmp");
    return 1;
  }
  const std::string dir = dir_template;
  Supervisor infra(dir, 0);
  Supervisor probes(dir, 0);
  int rc = 0;
  try {
    if (server) {
      start_local_discovery_server(infra, 20000 + domain);
    }
    const std::int64_t t0 = runtime::wall_time_ns();
    const std::string self = self_executable();
    std::vector<std::string> names;
    for (int i = 0; i < processes; ++i) {
      names.push_back("probe_" + std::to_string(i));
      probes.start(
          {names.back(),
           "probe",
           {self, "discovery-probe", "--child", "--expect", std::to_string(processes), "--t0-ns",
            std::to_string(t0), "--index", std::to_string(i), "--domain", std::to_string(domain),
            "--profile", profile, "--timeout", std::to_string(timeout_s)},
           false});
    }
    std::vector<double> times(names.size(), -2.0);
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0) + 5000);
    std::size_t done = 0;
    while (done < names.size() && std::chrono::steady_clock::now() < deadline) {
      done = 0;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (times[i] == -2.0) {
          if (const auto r = result_of(probes.log_path(names[i]))) times[i] = *r;
        }
        done += times[i] != -2.0 ? 1 : 0;
      }
      for (const auto& e : probes.poll()) {
        spdlog::error("discovery probe {} exited early ({}): {}", e.name, e.code,
                      probes.last_log_line(e.name));
        rc = 1;
      }
      if (rc != 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    double cpu_s = 0.0;
    const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
    for (const auto& n : names) {
      if (const auto st = scale::read_proc_stat(probes.pid(n))) {
        cpu_s += static_cast<double>(st->utime_ticks + st->stime_ticks) / tick;
      }
    }
    probes.stop_all(std::chrono::milliseconds(3000));
    infra.stop_all(std::chrono::milliseconds(2000));
    std::vector<double> matched;
    for (const double t : times) {
      if (t >= 0.0) matched.push_back(t);
    }
    const latency::Distribution d = latency::summarize(matched);  // -1 when none matched
    const double min_s = d.count > 0 ? d.min : -1.0;
    const double median_s = d.count > 0 ? d.p50 : -1.0;
    const double max_s = d.count > 0 ? d.max : -1.0;
    std::printf(
        "discovery probe: %d processes, profile %s, %s discovery, %s\n"
        "  matched every peer: %zu / %d; after the start min %.3f s, median %.3f s, max %.3f s\n"
        "  CPU of the probes until then: %.2f s (of %ld cores)\n",
        processes, profile.c_str(), server ? "server" : "simple", network.c_str(), matched.size(),
        processes, min_s, median_s, max_s, cpu_s, sysconf(_SC_NPROCESSORS_ONLN));
    if (!json_path.empty()) {
      std::ofstream f(json_path);
      f << "{\"processes\": " << processes << ", \"profile\": \"" << profile
        << "\", \"discovery\": \"" << (server ? "server" : "simple")
        << "\", \"matched\": " << matched.size() << ", \"min_s\": " << min_s
        << ", \"median_s\": " << median_s << ", \"max_s\": " << max_s << ", \"cpu_s\": " << cpu_s
        << "}\n";
      if (!f) {
        spdlog::error("coopctl discovery-probe: cannot write {}", json_path);
        rc = 1;
      }
    }
    if (rc == 0 && matched.size() != names.size()) rc = 4;
  } catch (const std::exception& e) {
    spdlog::error("coopctl discovery-probe: {}", e.what());
    probes.stop_all(std::chrono::milliseconds(2000));
    infra.stop_all(std::chrono::milliseconds(2000));
    rc = 1;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return rc;
}

}  // namespace coop::coopctl
