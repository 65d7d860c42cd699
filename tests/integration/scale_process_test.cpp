// `coopctl scale` on a small team: N = 4 UGVs in real time, a few seconds, through a discovery
// server (when fast-discovery-server is installed), then with simple discovery. The figures of its
// JSON must be sane: every agent of the plan found and fully matched (discovery time > 0 and
// bounded by the settle timeout), PSS and threads read for every process, CPU measured, losses
// counted per stream and reflected in the exit code, every periodic stream present. No speed is
// asserted. Bad options exit 2.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;
using google::protobuf::Struct;
using google::protobuf::Value;

std::string coopctl() { return bin("agents/coopctl/coopctl"); }

double number(const Struct& s, const std::string& key) {
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? -1.0 : it->second.number_value();
}
bool flag(const Struct& s, const std::string& key) {
  const auto it = s.fields().find(key);
  return it != s.fields().end() && it->second.bool_value();
}
std::string text(const Struct& s, const std::string& key) {
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? std::string() : it->second.string_value();
}
const google::protobuf::ListValue& list(const Struct& s, const std::string& key) {
  static const google::protobuf::ListValue kEmpty;
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? kEmpty : it->second.list_value();
}

TEST(Scale, SmallRealtimeTeamGivesSaneFigures) {
  const std::string out = "/tmp/coop-scale-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  const std::string json = out + "/scale.json";
  constexpr double kSettleTimeoutS = 30.0;
  // The server run first: its expected matches come from coopctl scale's own view of the graph
  // (a discovery super client), not from an earlier simple run.
  const bool server = ::access("/usr/bin/fast-discovery-server", X_OK) == 0;
  Process scale({coopctl(), "scale", "--ugvs", "4", "--duration", "3", "--settle-timeout",
                 std::to_string(kSettleTimeoutS), "--domain", std::to_string(unique_domain()),
                 "--discovery", server ? "server,simple" : "simple", "--out", out, "--json", json});
  const auto rc = scale.wait(300s);
  ASSERT_TRUE(rc.has_value()) << "coopctl scale did not finish";
  // 0: every run matched every agent and lost nothing; 4: a run lost samples (a figure of the
  // machine's load, checked against the JSON below); anything else is a failure of the tool.
  ASSERT_TRUE(*rc == 0 || *rc == 4) << *rc << scale.stdout_text() << scale.stderr_text();

  Struct doc;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(read_file(json), &doc).ok());
  const auto& runs = list(doc, "runs");
  // (with fast-discovery-server installed) a discovery server, then simple discovery
  ASSERT_EQ(runs.values_size(), server ? 2 : 1);
  EXPECT_EQ(text(runs.values(0).struct_value(), "discovery_mode"), server ? "server" : "simple");
  bool any_lost = false;
  for (const Value& r : runs.values()) {
    const Struct& run = r.struct_value();
    SCOPED_TRACE(text(run, "discovery_mode"));
    EXPECT_EQ(number(run, "ugvs"), 4.0);
    // recorder, mission, localizer, controller, weighting, uav, 4 UGVs, sim
    EXPECT_EQ(number(run, "expected_agents"), 11.0);
    EXPECT_EQ(number(run, "agents_found"), 11.0);

    const Struct& d = run.fields().at("discovery").struct_value();
    EXPECT_TRUE(flag(d, "complete"));
    EXPECT_GT(number(d, "time_s"), 0.0);
    EXPECT_LT(number(d, "time_s"), kSettleTimeoutS);
    EXPECT_GE(number(d, "time_s"), number(d, "last_start_s"));
    std::set<std::string> matched;
    for (const Value& a : list(d, "agents").values()) {
      const Struct& agent = a.struct_value();
      SCOPED_TRACE(text(agent, "agent"));
      EXPECT_TRUE(flag(agent, "complete"));
      EXPECT_GT(number(agent, "writers") + number(agent, "readers"), 0.0);
      EXPECT_EQ(number(agent, "matched_readers"), number(agent, "expected_matched_readers"));
      EXPECT_EQ(number(agent, "matched_writers"), number(agent, "expected_matched_writers"));
      EXPECT_EQ(number(agent, "incompatible"), 0.0);  // no QoS mismatch in the team
      matched.insert(text(agent, "agent"));
    }
    EXPECT_EQ(matched.size(), 11U);

    // Every process (the team, the recorder, coopctl launch; the discovery server) measured.
    EXPECT_GE(number(run, "processes"), 12.0);
    for (const Value& p : list(run, "process_list").values()) {
      const Struct& proc = p.struct_value();
      SCOPED_TRACE(text(proc, "name"));
      EXPECT_TRUE(flag(proc, "read"));
      EXPECT_GT(number(proc, "pss_mb"), 0.0);
      EXPECT_GE(number(proc, "rss_mb"), number(proc, "pss_mb"));
      EXPECT_GE(number(proc, "threads"), 1.0);
      EXPECT_GE(number(proc, "cpu_s"), 0.0);
    }
    EXPECT_GT(number(run, "window_s"), 2.5);
    EXPECT_GT(number(run, "cpu_team_pct"), 0.0);
    EXPECT_GE(number(run, "cpu_all_pct"), number(run, "cpu_team_pct"));

    // Every periodic stream of the team was there; the run's losses are its streams' losses,
    // and the exit code says whether there were any. (Whether a loaded 2-core machine loses
    // samples is not asserted: the tool's job is to count them.)
    EXPECT_GE(list(run, "streams").values_size(), 15);
    double stream_lost = 0.0;
    for (const Value& st : list(run, "streams").values()) {
      const Struct& stream = st.struct_value();
      SCOPED_TRACE(text(stream, "topic"));
      EXPECT_GE(number(stream, "lost"), 0.0);
      stream_lost += number(stream, "lost");
      EXPECT_GE(number(stream, "streams"), number(stream, "expected_streams"));
      EXPECT_GT(number(stream, "samples"), 0.0);
    }
    EXPECT_EQ(number(run, "lost"), stream_lost);
    // Rates and losses are the steady window's; the whole recording holds every gap of it.
    EXPECT_GE(number(run, "lost_whole_run"), number(run, "lost"));
    any_lost = any_lost || number(run, "lost") > 0.0;
    const Struct& chain = run.fields().at("chain").struct_value();
    EXPECT_EQ(text(chain, "topic"), "coop/ugv/wheel_cmd");
    EXPECT_GT(number(chain, "samples"), 0.0);
    EXPECT_LE(number(chain, "p50_us"), number(chain, "p99_us"));
    // The same chain where it ends, measured by the simulator itself over the whole run: at
    // least the steady window's frames, each a plausible latency.
    EXPECT_GE(number(chain, "sim_samples"), number(chain, "tap_samples"));
    EXPECT_GT(number(chain, "sim_p50_us"), 0.0);
    EXPECT_LE(number(chain, "sim_p50_us"), number(chain, "sim_p99_us"));
    EXPECT_LT(number(chain, "sim_p99_us"), 1e6);
  }
  EXPECT_EQ(*rc, any_lost ? 4 : 0) << "the exit code says whether a run lost samples";
  std::filesystem::remove_all(out);
}

TEST(Scale, BadOptionsExitWithUsage) {
  for (const auto& bad : std::vector<std::vector<std::string>>{{"--ugvs", "0"},
                                                               {"--ugvs", "4,x"},
                                                               {"--duration", "0"},
                                                               {"--ugvs", "65"},
                                                               {"--discovery", "gossip"}}) {
    std::vector<std::string> argv = {coopctl(), "scale"};
    argv.insert(argv.end(), bad.begin(), bad.end());
    Process p(argv);
    const auto rc = p.wait(30s);
    ASSERT_TRUE(rc.has_value());
    EXPECT_EQ(*rc, 2) << bad[0] << " " << bad[1];
  }
}

// `coopctl discovery-probe`: a few bare processes, each matched with every other, with simple
// discovery and (if installed) a discovery server; the figures are ordered and the CPU read.
TEST(DiscoveryProbe, EveryProbeMatchesEveryOther) {
  std::vector<std::vector<std::string>> modes = {{}};
  if (::access("/usr/bin/fast-discovery-server", X_OK) == 0) {
    modes.push_back({"--server"});
  }
  for (const auto& mode : modes) {
    SCOPED_TRACE(mode.empty() ? "simple" : "server");
    const std::string json = "/tmp/coop-probe-" + std::to_string(getpid()) + ".json";
    std::vector<std::string> argv = {coopctl(),     "discovery-probe",
                                     "--processes", "4",
                                     "--domain",    std::to_string(unique_domain()),
                                     "--json",      json};
    argv.insert(argv.end(), mode.begin(), mode.end());
    Process probe(argv);
    const auto rc = probe.wait(60s);
    ASSERT_TRUE(rc.has_value()) << "coopctl discovery-probe did not finish";
    ASSERT_EQ(*rc, 0) << probe.stdout_text() << probe.stderr_text();
    EXPECT_NE(probe.stdout_text().find("matched every peer: 4 / 4"), std::string::npos)
        << probe.stdout_text();
    Struct doc;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(read_file(json), &doc).ok());
    EXPECT_EQ(number(doc, "matched"), 4.0);
    EXPECT_EQ(text(doc, "discovery"), mode.empty() ? "simple" : "server");
    EXPECT_GT(number(doc, "min_s"), 0.0);
    EXPECT_LE(number(doc, "min_s"), number(doc, "median_s"));
    EXPECT_LE(number(doc, "median_s"), number(doc, "max_s"));
    EXPECT_LT(number(doc, "max_s"), 20.0) << "the default timeout";
    EXPECT_GT(number(doc, "cpu_s"), 0.0);
    std::filesystem::remove(json);
  }
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"--processes", "1"}, {"--processes", "120"}, {"--timeout", "0"}}) {
    Process p({coopctl(), "discovery-probe", bad[0], bad[1]});
    const auto rc = p.wait(30s);
    ASSERT_TRUE(rc.has_value());
    EXPECT_EQ(*rc, 2) << bad[0] << " " << bad[1];
  }
}

}  // namespace
}  // namespace coop::testing
