// Process-level tests of coop_record: a heartbeat publisher recorded, the recorder killed with
// SIGKILL mid-run (the file stays readable, samples in order, unfinished tail reported) or
// stopped with SIGTERM (a complete file that the official TypeScript reader accepts), and a
// lockstep recording of coop_sim that loses no sample.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "coop/dds/topics.hpp"
#include "coop/mcap/reader.hpp"
#include "sensorsPubSubTypes.h"
#include "simPubSubTypes.h"
#include "statusPubSubTypes.h"
#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string record() { return bin("agents/recorder/coop_record"); }
std::string heartbeat() { return bin("agents/heartbeat/coop_heartbeat"); }
std::string dump() { return bin("core/mcap/coop_mcap_dump"); }
std::string csv() { return bin("core/mcap/coop_mcap_csv"); }

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) {
      cells.push_back(c);
    }
    rows.push_back(cells);
  }
  return rows;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<std::size_t>(it - header.begin());
}

std::string temp_path(const std::string& name) {
  return "/tmp/coop-mcap-" + name + "-" + std::to_string(getpid()) + ".mcap";
}

bool wait_for_output(Process& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (p.stdout_text().find(text) != std::string::npos) {
      return true;
    }
    if (!p.running()) {
      return false;
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

template <class T, class PubSub>
T decode(const mcap::Message& m) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(m.data.size()));
  std::copy(m.data.begin(), m.data.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(m.data.size());
  T sample;
  EXPECT_TRUE(type.deserialize(&payload, &sample)) << m.topic;
  return sample;
}

struct Beats {
  std::vector<std::uint64_t> seqs;
  std::size_t bad_stamps = 0;
};

/// The coop/status samples of agent `name`, checking the MCAP stamps against the header.
Beats beats_of(const std::vector<mcap::Message>& messages, const std::string& name) {
  Beats b;
  for (const mcap::Message& m : messages) {
    if (m.topic != "coop/status") {
      continue;
    }
    const auto s = decode<AgentStatus, AgentStatusPubSubType>(m);
    if (s.agent() != name) {
      continue;
    }
    b.seqs.push_back(s.header().seq());
    if (m.sequence != static_cast<std::uint32_t>(s.header().seq()) ||
        m.publish_time_ns != static_cast<std::uint64_t>(s.header().wall_time_ns()) ||
        m.log_time_ns < m.publish_time_ns) {
      ++b.bad_stamps;
    }
  }
  return b;
}

std::size_t count_beats_on_disk(const std::string& path, const std::string& name) {
  try {
    mcap::Reader r = mcap::Reader::open(path);
    return beats_of(r.read_messages(), name).seqs.size();
  } catch (const mcap::Error&) {
    return 0;  // not created yet
  }
}

/// Runs coop_record and a 50 Hz heartbeat until `beats` beats are on disk, then sends `sig`.
std::string record_heartbeats(const std::string& tag, int sig, std::size_t beats, int* rc) {
  const std::string domain = std::to_string(unique_domain());
  const std::string out = temp_path(tag);
  Process rec({record(), "--domain", domain, "--out", out, "--name", "rec_" + tag});
  EXPECT_TRUE(wait_for_output(rec, "state running", 10s)) << rec.stdout_text() << rec.stderr_text();
  Process hb({heartbeat(), "--domain", domain, "--rate", "50", "--name", "hb_" + tag});
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (count_beats_on_disk(out, "hb_" + tag) < beats &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
  }
  rec.signal(sig);
  *rc = rec.wait(5s).value_or(-1);
  hb.signal(SIGTERM);
  EXPECT_EQ(hb.wait(5s).value_or(-1), 0);
  EXPECT_TRUE(rec.stderr_text().empty() || sig == SIGKILL) << rec.stderr_text();
  return out;
}

void expect_in_order(const Beats& b, std::size_t at_least) {
  EXPECT_GE(b.seqs.size(), at_least);
  EXPECT_EQ(b.bad_stamps, 0u) << "MCAP sequence/publish_time must come from the header";
  for (std::size_t i = 1; i < b.seqs.size(); ++i) {
    ASSERT_GT(b.seqs[i], b.seqs[i - 1]) << "beat " << i << " out of order";
  }
}

TEST(McapRecord, KilledRecorderLeavesAReadableFileWithTheBeatsInOrder) {
  int rc = 0;
  const std::string out = record_heartbeats("kill", SIGKILL, 60, &rc);
  EXPECT_EQ(rc, 128 + SIGKILL);
  mcap::ScanReport report;
  std::vector<mcap::Message> messages;
  ASSERT_NO_THROW({
    mcap::Reader r = mcap::Reader::open(out);
    EXPECT_FALSE(r.has_footer());
    messages = r.read_messages(&report);
  });
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_FALSE(report.finished);
  EXPECT_TRUE(report.truncated) << "the unfinished tail must be reported";
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings.back().find("unfinished MCAP file"), std::string::npos)
      << report.warnings.back();
  expect_in_order(beats_of(messages, "hb_kill"), 60);

  Process d({dump(), out});
  EXPECT_EQ(d.wait(10s).value_or(-1), 0) << d.stdout_text();
  EXPECT_NE(d.stdout_text().find("state: UNFINISHED"), std::string::npos) << d.stdout_text();
  std::remove(out.c_str());
}

TEST(McapRecord, SigtermWritesACompleteFileWithTheWireBytes) {
  int rc = 0;
  const std::string out = record_heartbeats("term", SIGTERM, 40, &rc);
  EXPECT_EQ(rc, 0);
  mcap::Reader r = mcap::Reader::open(out);
  EXPECT_TRUE(r.has_footer());
  EXPECT_TRUE(r.has_summary());
  mcap::ScanReport report;
  const auto messages = r.read_messages(&report);
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_TRUE(report.finished);
  EXPECT_TRUE(report.warnings.empty()) << ::testing::PrintToString(report.warnings);
  ASSERT_TRUE(r.summary_statistics().has_value());
  EXPECT_EQ(r.summary_statistics()->message_count, messages.size());
  expect_in_order(beats_of(messages, "hb_term"), 40);
  // Every table topic has its channel; the payload is the wire's XCDR1 (little-endian CDR
  // encapsulation) and re-encodes to the same bytes.
  EXPECT_EQ(r.channels().size(), coop::dds::all_topics().size()) << "one channel per topic";
  const mcap::Channel* events = r.find_channel("coop/events");
  ASSERT_NE(events, nullptr);
  EXPECT_EQ(r.schemas().at(events->schema_id).name, "coop::TeamEvent");
  EXPECT_EQ(r.schemas().at(events->schema_id).encoding, "omgidl");
  for (const mcap::Message& m : messages) {
    ASSERT_GE(m.data.size(), 4u);
    EXPECT_EQ(m.data[0], 0x00);
    EXPECT_EQ(m.data[1], 0x01);
    auto s = decode<AgentStatus, AgentStatusPubSubType>(m);
    AgentStatusPubSubType type;
    eprosima::fastrtps::rtps::SerializedPayload_t again(type.getSerializedSizeProvider(&s)());
    ASSERT_TRUE(type.serialize(&s, &again));
    ASSERT_EQ(std::vector<std::uint8_t>(again.data, again.data + again.length), m.data);
  }
  std::remove(out.c_str());
}

/// Records a 2 s lockstep run of coop_sim (two UGVs, one obstacle) and returns the file.
std::string record_lockstep_run(const std::string& tag) {
  const std::string scenario = "/tmp/coop-mcap-" + tag + "-" + std::to_string(getpid()) + ".txtpb";
  std::ofstream(scenario) << R"(name: "rec"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.2 } }
obstacles { center_m { x: 2 y: 0 } radius_m: 0.2 }
seed: 3
)";
  const std::string domain = std::to_string(unique_domain());
  const std::string out = temp_path(tag);
  const std::string name = "rec_" + tag;
  Process rec(
      {record(), "--domain", domain, "--time-mode", "lockstep", "--out", out, "--name", name});
  Process sim({bin("sim/app/coop_sim"), "--domain", domain, "--time-mode", "lockstep", "--scenario",
               scenario, "--duration", "2", "--lockstep-agents", name});
  EXPECT_EQ(sim.wait(60s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  rec.signal(SIGTERM);
  EXPECT_EQ(rec.wait(5s).value_or(-1), 0) << rec.stderr_text();
  EXPECT_EQ(sim.stdout_text().find("lockstep tick"), std::string::npos)
      << "a lockstep wait timed out:\n"
      << sim.stdout_text();
  std::remove(scenario.c_str());
  return out;
}

TEST(McapRecord, LockstepRecordingOfTheSimulatorLosesNoSample) {
  const std::string out = record_lockstep_run("lockstep");
  mcap::ScanReport report;
  const auto messages = mcap::Reader::open(out).read_messages(&report);
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_TRUE(report.finished);
  std::vector<std::uint64_t> truth;
  std::size_t imu = 0;
  for (const mcap::Message& m : messages) {
    if (m.topic == "coop/sim/ground_truth") {
      truth.push_back(decode<GroundTruth, GroundTruthPubSubType>(m).header().seq());
    } else if (m.topic == "coop/uav/imu") {
      ++imu;
    }
  }
  // 2 s of ground truth at 100 Hz, every one of them, in order.
  ASSERT_EQ(truth.size(), 200u);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    ASSERT_EQ(truth[i], i + 1);
  }
  EXPECT_GT(imu, 0u);

  // The CSV export decodes every recorded topic from the schemas in the file, and agrees with
  // Fast DDS's own decoding.
  const std::string dir = out + ".csv";
  Process export_csv({csv(), out, "--csv", dir});
  ASSERT_EQ(export_csv.wait(30s).value_or(-1), 0) << export_csv.stderr_text();
  const auto rows = read_csv(dir + "/coop_sim_ground_truth.csv");
  ASSERT_EQ(rows.size(), 201u);
  const std::size_t seq = column(rows[0], "header.seq");
  const std::size_t x = column(rows[0], "uav.position_m.x");
  EXPECT_EQ(rows[0][0], "log_time_ns");
  std::size_t i = 0;
  for (const mcap::Message& m : messages) {
    if (m.topic == "coop/sim/ground_truth") {
      const auto g = decode<GroundTruth, GroundTruthPubSubType>(m);
      ++i;
      ASSERT_EQ(rows[i][seq], std::to_string(g.header().seq()));
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", g.uav().position_m().x());
      ASSERT_EQ(rows[i][x], buf);
    }
  }
  const auto status = read_csv(dir + "/coop_status.csv");
  ASSERT_GE(status.size(), 2u);
  EXPECT_EQ(status[0][1], "robot_id") << "the robot id comes right after the time";
  std::filesystem::remove_all(dir);
  std::remove(out.c_str());
}

TEST(McapRecord, OfficialTypeScriptReaderAndFoxgloveDecoderAcceptARecording) {
  const std::string conformance = COOP_MCAP_CONFORMANCE_DIR;
  const std::string log = temp_path("npm") + ".log";
  const int install =
      std::system((conformance + "/npm_install.sh " + COOP_BIN_DIR + " >" + log + " 2>&1").c_str());
  if (WIFEXITED(install) && WEXITSTATUS(install) == 77) {
    GTEST_SKIP() << "node/npm or @mcap/core not available";
  }
  ASSERT_EQ(install, 0) << "npm_install.sh failed";
  const std::string modules = std::string(COOP_BIN_DIR) + "/mcap_conformance";
  // A lockstep run of the simulator: every sensor type, decoded by Foxglove's deserializer.
  const std::string out = record_lockstep_run("ts");
  const std::string json = out + ".json";
  ASSERT_EQ(std::system((dump() + " --json " + out + " >" + json).c_str()), 0);
  const std::string check_log = out + ".check";
  const int check = std::system(("node " + conformance + "/check.mjs " + modules + " complete " +
                                 out + " " + json + " >" + check_log + " 2>&1")
                                    .c_str());
  std::ifstream in(check_log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(check, 0) << text.str();
  EXPECT_NE(text.str().find("ok: "), std::string::npos) << text.str();
  std::set<std::string_view> types;  // one schema per type (some types serve two topics)
  for (const auto& t : coop::dds::all_topics()) types.insert(t.type_name);
  EXPECT_NE(text.str().find(std::to_string(types.size()) + " omgidl schemas parsed"),
            std::string::npos)
      << text.str();
  for (const std::string& f : {out, json, check_log, log}) {
    std::remove(f.c_str());
  }
}

}  // namespace
}  // namespace coop::testing
