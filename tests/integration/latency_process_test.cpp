// `coopctl latency` on a real recording: a 5 s lockstep run of the whole team (paper_sim2,
// launched by coopctl) is recorded, and the figures of `coopctl latency RUN_DIR --json F` must be
// sane: every periodic topic of the run present, no sample lost in lockstep, p50 <= p99 <= max,
// the control chain present step by step. No speed is asserted. Bad input gives a clear error
// naming the file; a cut recording is read to its last complete record.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "coop/dds/topics.hpp"
#include "support/process.hpp"

#ifndef COOP_SOURCE_DIR
#error "COOP_SOURCE_DIR must be defined"
#endif

namespace coop::testing {
namespace {

using namespace std::chrono_literals;
using google::protobuf::Struct;
using google::protobuf::Value;

std::string coopctl() { return bin("agents/coopctl/coopctl"); }

Struct parse_json(const std::string& path) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(read_file(path), &s);
  EXPECT_TRUE(status.ok()) << path << ": " << status.ToString();
  return s;
}

double number(const Struct& s, const std::string& key) {
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? -1.0 : it->second.number_value();
}

const Struct& field(const Struct& s, const std::string& key) {
  static const Struct kEmpty;
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? kEmpty : it->second.struct_value();
}

void expect_ordered(const Struct& d, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_GT(number(d, "count"), 0.0);
  EXPECT_LE(number(d, "min"), number(d, "p50"));
  EXPECT_LE(number(d, "p50"), number(d, "p90"));
  EXPECT_LE(number(d, "p90"), number(d, "p99"));
  EXPECT_LE(number(d, "p99"), number(d, "max"));
}

TEST(Latency, LockstepRecordingGivesSaneFigures) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-latency-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  Process ctl({coopctl(), "launch",
               std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim2.txtpb",
               "--domain", std::to_string(domain), "--out", out, "--time-mode", "lockstep",
               "--duration", "5"});
  const auto rc = ctl.wait(240s);
  ASSERT_TRUE(rc.has_value()) << "coopctl launch did not finish";
  ASSERT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();

  const std::string json = out + "/latency.json";
  Process lat({coopctl(), "latency", out, "--json", json});
  const auto lrc = lat.wait(120s);
  ASSERT_TRUE(lrc.has_value());
  ASSERT_EQ(*lrc, 0) << lat.stdout_text() << lat.stderr_text();
  std::printf("%s", lat.stdout_text().c_str());
  EXPECT_NE(lat.stdout_text().find("control chain"), std::string::npos);

  const Struct report = parse_json(json);
  EXPECT_EQ(report.fields().at("mode").string_value(), "recording");
  EXPECT_GT(number(report, "samples"), 1000.0);
  std::set<std::string> seen;
  for (const Value& v : report.fields().at("topics").list_value().values()) {
    const Struct& t = v.struct_value();
    const std::string name = t.fields().at("topic").string_value();
    seen.insert(name);
    SCOPED_TRACE(name);
    const dds::TopicInfo* info = dds::find_topic(name);
    ASSERT_NE(info, nullptr) << "only topics of the table are reported";
    EXPECT_GT(number(t, "samples"), 0.0);
    EXPECT_EQ(number(field(t, "hop_us"), "count"), number(t, "samples"));
    if (info->rate_hz > 0.0) {
      expect_ordered(field(t, "hop_us"), "hop");
      expect_ordered(field(t, "e2e_us"), "end to end");
      EXPECT_EQ(number(t, "restarts"), 0.0) << "nothing restarts in this run";
      // Lockstep: every stream and command sample of a tick is delivered (reliable variants)
      // and the recorder takes part in the lockstep, so nothing is lost. Status is best effort.
      if (info->qos == "stream" || info->qos == "command" || info->qos == "actuator") {
        EXPECT_EQ(number(t, "lost"), 0.0) << "lockstep loses no sample";
      }
      EXPECT_GE(number(field(t, "inter_arrival_us"), "count"), 1.0);
      EXPECT_GE(number(t, "jitter_us"), 0.0);
    }
  }
  // Every periodic topic of an ideal-kinematics run (rotor and wheel speeds are the actuators
  // of the full-dynamics mode only).
  for (const auto& info : dds::all_topics()) {
    const std::string name(info.name);
    if (info.rate_hz > 0.0 && name != "coop/uav/rotor_cmd" && name != "coop/ugv/wheel_cmd") {
      EXPECT_EQ(seen.count(name), 1u) << name << " missing from the report";
    }
  }
  // The control chain, step by step: camera -> estimates -> commands -> actuation, each derived
  // from an upstream sample.
  std::vector<std::string> chain;
  for (const Value& v : report.fields().at("chain").list_value().values()) {
    const Struct& step = v.struct_value();
    const std::string name = step.fields().at("topic").string_value();
    chain.push_back(name);
    SCOPED_TRACE(name);
    expect_ordered(field(step, "e2e_us"), "chain end to end");
    if (name != "coop/uav/camera") {
      EXPECT_GT(number(step, "derived"), 0.0) << "derived from an upstream sample";
    }
  }
  const std::vector<std::string> expected = {"coop/uav/camera",        "coop/localizer/estimates",
                                             "coop/controller/status", "coop/uav/velocity_cmd",
                                             "coop/ugv/velocity_cmd",  "coop/sim/uav_velocity",
                                             "coop/sim/ugv_velocity"};
  EXPECT_EQ(chain, expected);

  // A window of the recording (--from/--to, s after its first message): only its messages.
  const std::string window_json = out + "/window.json";
  Process win({coopctl(), "latency", out, "--from", "0.5", "--to", "1.5", "--json", window_json});
  ASSERT_EQ(win.wait(60s).value_or(-1), 0) << win.stdout_text() << win.stderr_text();
  const Struct windowed = parse_json(window_json);
  EXPECT_GT(number(windowed, "samples"), 0.0);
  EXPECT_LT(number(windowed, "samples"), number(report, "samples"));
  EXPECT_LE(number(windowed, "duration_s"), 1.0 + 1e-6) << "messages of one second only";
  EXPECT_GT(number(windowed, "duration_s"), 0.5);
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"--from", "2", "--to", "1"}, {"--from", "-1"}, {"--live", "--from", "1"}}) {
    std::vector<std::string> argv = {coopctl(), "latency"};
    if (bad[0] != "--live") argv.push_back(out);
    argv.insert(argv.end(), bad.begin(), bad.end());
    Process p(argv);
    EXPECT_EQ(p.wait(30s).value_or(-1), 2) << bad[0] << " " << bad[1];
  }

  // A copy cut in the middle (a killed recorder) is read to its last complete record.
  const std::string cut = out + "/cut.mcap";
  {
    const std::string bytes = read_file(out + "/recording.mcap");
    std::ofstream(cut, std::ios::binary).write(bytes.data(), bytes.size() / 2);
  }
  Process partial({coopctl(), "latency", cut});
  ASSERT_EQ(partial.wait(60s).value_or(-1), 0) << partial.stdout_text() << partial.stderr_text();
  EXPECT_NE(partial.stdout_text().find("unfinished recording"), std::string::npos)
      << partial.stdout_text();
  std::filesystem::remove_all(out);
}

TEST(Latency, BadInputNamesTheFile) {
  const std::string missing = "/tmp/coop-latency-missing-" + std::to_string(getpid()) + ".mcap";
  Process a({coopctl(), "latency", missing});
  EXPECT_EQ(a.wait(30s).value_or(-1), 1);
  EXPECT_NE((a.stdout_text() + a.stderr_text()).find(missing), std::string::npos)
      << a.stdout_text() << a.stderr_text();

  const std::string garbage = "/tmp/coop-latency-garbage-" + std::to_string(getpid()) + ".mcap";
  std::ofstream(garbage) << "this is not an MCAP file\n";
  Process b({coopctl(), "latency", garbage});
  EXPECT_EQ(b.wait(30s).value_or(-1), 1);
  const std::string text = b.stdout_text() + b.stderr_text();
  EXPECT_NE(text.find(garbage), std::string::npos) << text;
  EXPECT_NE(text.find("not an MCAP file"), std::string::npos) << text;
  std::remove(garbage.c_str());

  Process c({coopctl(), "latency"});
  EXPECT_EQ(c.wait(30s).value_or(-1), 2) << "no target: usage";
}

}  // namespace
}  // namespace coop::testing
