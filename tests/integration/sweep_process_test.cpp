// QoS experiments through real processes (issue 9): a tiny `coopctl sweep` (two cells of a few
// seconds, best effort against reliable streams, with a lease and a camera rate set for both)
// must write sweep.csv with sane figures and the plots, and the QoS the team's writers announce
// (seen by the sweep's discovery probe) and log must be the cell's; a bad grid is refused before
// anything runs; `coopctl latency --ping` / `--pong` measure round trips on loopback and refuse
// a pong whose QoS does not match.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "support/process.hpp"

#ifndef COOP_SOURCE_DIR
#error "COOP_SOURCE_DIR must be defined"
#endif

namespace coop::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using google::protobuf::Struct;

std::string coopctl() { return bin("agents/coopctl/coopctl"); }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, sep);) out.push_back(x);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

/// sweep.csv as one map column -> value per row (no field of this test holds a comma).
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  const auto lines = split(read_file(path), '\n');
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const auto header = split(lines[0], ',');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const auto fields = split(lines[i], ',');
    EXPECT_EQ(fields.size(), header.size()) << lines[i];
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < fields.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

double num(const std::map<std::string, std::string>& row, const std::string& column) {
  const auto it = row.find(column);
  EXPECT_NE(it, row.end()) << "no column " << column;
  if (it == row.end() || it->second.empty()) return NAN;
  return std::strtod(it->second.c_str(), nullptr);
}

bool is_png(const std::string& path) {
  const std::string bytes = read_file(path);
  return bytes.size() > 1000 && bytes.compare(1, 3, "PNG") == 0;
}

TEST(Sweep, TinyGridWritesCsvPlotsAndTheCellsQos) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-sweep-" + std::to_string(getpid());
  fs::remove_all(out);
  Process sweep({coopctl(), "sweep",
                 std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim2.txtpb",
                 "--grid",
                 "qos.reliability=best_effort,reliable;qos.lease_ms=400;rates.camera_hz=20",
                 "--duration", "3", "--out", out, "--domain", std::to_string(domain)});
  const auto rc = sweep.wait(300s);
  ASSERT_TRUE(rc.has_value()) << "coopctl sweep did not finish";
  std::printf("%s", sweep.stdout_text().c_str());
  ASSERT_EQ(*rc, 0) << sweep.stdout_text() << sweep.stderr_text();

  const auto rows = read_csv(out + "/sweep.csv");
  ASSERT_EQ(rows.size(), 2u);
  const char* reliability[] = {"best_effort", "reliable"};
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& r = rows[k];
    SCOPED_TRACE(r.at("cell"));
    EXPECT_EQ(r.at("qos.reliability"), reliability[k]);
    EXPECT_EQ(r.at("status"), "ok");
    EXPECT_EQ(r.at("exit_code"), "0");
    EXPECT_GT(num(r, "samples"), 1000.0);
    EXPECT_GE(num(r, "lost"), 0.0);
    EXPECT_LE(num(r, "loss_ratio"), 0.05) << "loopback, a light team: few losses if any";
    EXPECT_GE(num(r, "deadline_misses"), 0.0);
    for (const char* hop : {"camera", "estimates", "uav_cmd", "ugv_cmd", "ugv_act"}) {
      SCOPED_TRACE(hop);
      const std::string h = hop;
      EXPECT_GT(num(r, h + "_hop_p50_us"), 0.0);
      EXPECT_LE(num(r, h + "_hop_p50_us"), num(r, h + "_hop_p90_us"));
      EXPECT_LE(num(r, h + "_hop_p90_us"), num(r, h + "_hop_p99_us"));
      EXPECT_LE(num(r, h + "_hop_p99_us"), num(r, h + "_hop_max_us"));
      EXPECT_LT(num(r, h + "_hop_p50_us"), 100000.0) << "a hop on loopback is not 100 ms";
    }
    EXPECT_EQ(r.at("chain_topic"), "coop/sim/ugv_velocity") << "paper_sim2: ideal kinematics";
    EXPECT_GT(num(r, "chain_e2e_p50_us"), 0.0);
    EXPECT_LE(num(r, "chain_e2e_p50_us"), num(r, "chain_e2e_p99_us"));
    EXPECT_LE(num(r, "chain_e2e_p99_us"), num(r, "chain_e2e_max_us"));
    // The task ran: paper_sim2's 0.214 falls to about 0.012 in 3 s (k_p = 1). (ep_initial is
    // the first recorded cycle's, which in realtime may be one before the first estimate: 0.)
    EXPECT_GT(num(r, "ep_final"), 0.0);
    EXPECT_LT(num(r, "ep_final"), 0.1);
    EXPECT_GE(num(r, "ep_initial"), 0.0);
    EXPECT_GT(num(r, "records"), 1000.0);
    // What the team's writers announced in discovery: the cell's reliability, the lease (400 ms)
    // on the UGVs' presence (coop/ugv/oa) and the table's 50 ms deadline on the UGV commands.
    EXPECT_EQ(r.at("probe_camera_reliability"), reliability[k]);
    EXPECT_NEAR(num(r, "probe_ugv_oa_lease_ms"), 400.0, 1e-6);
    EXPECT_NEAR(num(r, "probe_ugv_cmd_deadline_ms"), 50.0, 1e-6);
    EXPECT_GT(num(r, "probe_writers"), 20.0);

    const std::string cell = out + "/" + r.at("cell");
    // Every process got the cell's settings and said so; no endpoint pair mismatched.
    for (const char* agent : {"sim", "uav", "ugv_1", "controller", "recorder"}) {
      const std::string log = read_file(cell + "/run/logs/" + agent + ".log");
      EXPECT_NE(log.find(std::string("endpoint QoS: periodic streams ") +
                         (k == 0 ? "best effort" : "reliable")),
                std::string::npos)
          << agent << ":\n"
          << log;
      EXPECT_NE(log.find("presence (and lockstep command) lease 400 ms"), std::string::npos)
          << agent;
      EXPECT_EQ(log.find("QoS MISMATCH"), std::string::npos) << agent << ":\n" << log;
    }
    EXPECT_NE(read_file(cell + "/scenario.txtpb").find("camera_hz: 20"), std::string::npos);
    // The camera ran at the cell's 20 Hz of sim time: about 60 frames in the 3 s (30 Hz would
    // give 90), whatever the real-time factor of the loaded machine.
    Struct latency;
    ASSERT_TRUE(
        google::protobuf::util::JsonStringToMessage(read_file(cell + "/latency.json"), &latency)
            .ok());
    double frames = -1.0;
    for (const auto& v : latency.fields().at("topics").list_value().values()) {
      const Struct& t = v.struct_value();
      if (t.fields().at("topic").string_value() == "coop/uav/camera") {
        frames = t.fields().at("samples").number_value();
      }
    }
    EXPECT_NEAR(frames, 60.0, 8.0);
  }
  EXPECT_NE(sweep.stdout_text().find("e2e to ugv_cmd"), std::string::npos) << "the table";
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* png : {"latency.png", "hops.png", "task_error.png"}) {
      EXPECT_TRUE(is_png(out + "/" + png)) << png;
    }
  }
  fs::remove_all(out);
}

TEST(Sweep, BadGridIsRefusedBeforeAnyRun) {
  const std::string out = "/tmp/coop-sweep-bad-" + std::to_string(getpid());
  fs::remove_all(out);
  const std::string scenario =
      std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim2.txtpb";
  Process a({coopctl(), "sweep", scenario, "--grid", "qos.relability=reliable", "--out", out});
  EXPECT_EQ(a.wait(30s).value_or(-1), 2);
  EXPECT_NE(a.stderr_text().find("unknown key 'qos.relability'"), std::string::npos)
      << a.stderr_text();
  Process b({coopctl(), "sweep", scenario, "--grid", "qos.depth=8,0", "--out", out});
  EXPECT_EQ(b.wait(30s).value_or(-1), 2);
  EXPECT_NE(b.stderr_text().find("qos.depth: 0 is outside 1..256"), std::string::npos)
      << b.stderr_text();
  Process c({coopctl(), "sweep", scenario, "--grid", "qos.reliability=best_effort", "--out", out,
             "--time-mode", "lockstep"});
  EXPECT_EQ(c.wait(30s).value_or(-1), 2);
  EXPECT_NE(c.stderr_text().find("lockstep"), std::string::npos) << c.stderr_text();
  EXPECT_FALSE(fs::exists(out)) << "nothing ran";
}

Struct ping(int domain, const std::vector<std::string>& extra, const std::string& wait_s, int* rc,
            std::string* text) {
  const std::string json =
      "/tmp/coop-ping-" + std::to_string(getpid()) + "-" + std::to_string(domain) + ".json";
  std::remove(json.c_str());
  std::vector<std::string> argv = {
      coopctl(), "latency", "--ping",  "--domain", std::to_string(domain),
      "--rate",  "200",     "--count", "300",      "--wait",
      wait_s,    "--json",  json};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Process p(argv);
  *rc = p.wait(60s).value_or(-1);
  *text = p.stdout_text() + p.stderr_text();
  Struct s;
  if (*rc == 0) {
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(read_file(json), &s).ok()) << *text;
  }
  std::remove(json.c_str());
  return s;
}

double field(const Struct& s, const std::string& key, const std::string& sub = "") {
  const auto it = s.fields().find(key);
  if (it == s.fields().end()) return NAN;
  if (sub.empty()) return it->second.number_value();
  const auto& inner = it->second.struct_value().fields();
  const auto jt = inner.find(sub);
  return jt == inner.end() ? NAN : jt->second.number_value();
}

TEST(Ping, RoundTripsOnLoopbackWithTheSameQosAtBothEnds) {
  for (const std::string qos : {"", "reliability=reliable,depth=8"}) {
    SCOPED_TRACE(qos.empty() ? "XML profiles" : qos);
    const int domain = unique_domain() + (qos.empty() ? 0 : 1);
    std::vector<std::string> pong_argv = {
        coopctl(), "latency", "--pong", "--domain", std::to_string(domain), "--duration", "60"};
    std::vector<std::string> extra;
    if (!qos.empty()) {
      pong_argv.insert(pong_argv.end(), {"--qos", qos});
      extra = {"--qos", qos};
    }
    Process pong(pong_argv);
    int rc = -1;
    std::string text;
    const Struct s = ping(domain, extra, "15", &rc, &text);
    ASSERT_EQ(rc, 0) << text;
    std::printf("%s", text.c_str());
    EXPECT_NE(text.find("RTT/2"), std::string::npos) << text;
    EXPECT_EQ(field(s, "sent"), 300.0);
    EXPECT_EQ(field(s, "received") + field(s, "lost"), 300.0);
    if (qos.empty()) {
      EXPECT_LE(field(s, "lost"), 6.0) << "best effort on loopback: few losses if any";
    } else {
      EXPECT_EQ(field(s, "lost"), 0.0) << "reliable: nothing lost";
    }
    EXPECT_GT(field(s, "rtt_us", "p50"), 0.0);
    EXPECT_LE(field(s, "rtt_us", "p50"), field(s, "rtt_us", "p90"));
    EXPECT_LE(field(s, "rtt_us", "p90"), field(s, "rtt_us", "p99"));
    EXPECT_LE(field(s, "rtt_us", "p99"), field(s, "rtt_us", "max"));
    EXPECT_LT(field(s, "rtt_us", "p50"), 50000.0) << "a loopback round trip is not 50 ms";
    EXPECT_DOUBLE_EQ(field(s, "one_way_us", "p50"), field(s, "rtt_us", "p50") / 2.0);
    EXPECT_GE(field(s, "payload_bytes"), 256.0);
    EXPECT_EQ(s.fields().at("pong").string_value(), "coopctl_pong");
    pong.signal(SIGTERM);
    ASSERT_EQ(pong.wait(10s).value_or(-1), 0) << pong.stdout_text();
    EXPECT_NE(pong.stdout_text().find("from 1 sender(s)"), std::string::npos) << pong.stdout_text();
  }
}

TEST(Ping, MismatchedQosIsReportedNotSilent) {
  const int domain = unique_domain() + 2;
  Process pong({coopctl(), "latency", "--pong", "--domain", std::to_string(domain), "--qos",
                "reliability=reliable", "--duration", "60"});
  int rc = -1;
  std::string text;
  ping(domain, {}, "4", &rc, &text);
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("QoS MISMATCH on coop/latency/ping"), std::string::npos) << text;
  EXPECT_NE(text.find("same --qos"), std::string::npos) << text;
  pong.signal(SIGTERM);
  pong.wait(10s);
  EXPECT_NE(pong.stdout_text().find("QoS MISMATCH"), std::string::npos) << pong.stdout_text();
}

}  // namespace
}  // namespace coop::testing
