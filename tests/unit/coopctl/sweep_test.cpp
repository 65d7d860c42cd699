// coopctl sweep's DDS-free part: grid parsing, cells, scenario generation (team size, QoS,
// rates), the latency figures of a cell, CSV, table and plots; and the deadline-miss count of
// the latency statistics it reports.
#include "sweep.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace coop::coopctl::sweep {
namespace {

constexpr double kPi = 3.14159265358979323846;

// paper_sim2's team: four UGVs, formation radius 0.5 m, the UAV at 1.5 m.
const char* kBase = R"(name: "base"
uav { position_m { x: 0.3 y: -0.2 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.6 y: 0.1 } }
ugvs { id: 2 position_m { x: 0.05 y: 0.55 } }
ugvs { id: 3 position_m { x: -0.5 y: -0.1 } }
ugvs { id: 4 position_m { x: 0.1 y: -0.7 } }
obstacles { center_m { x: 2.26 y: 0.25 } radius_m: 0.2 }
mission { gamma_star: 0.0625 formation_radius_m: 0.5 formation_enabled: true k_p { x: 1 y: 1 z: 1 }
          k_s: 1 scheme: SCHEME_2_ADAPTIVE }
)";

scenario::Scenario base() { return scenario::parse_scenario(kBase, "base.txtpb"); }

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, sep);) out.push_back(x);
  return out;
}

TEST(SweepGrid, ParsesAxesInOrder) {
  const auto axes =
      parse_grid(" qos.reliability=best_effort,reliable ; ugvs=4,8;rates.camera_hz=30");
  ASSERT_EQ(axes.size(), 3u);
  EXPECT_EQ(axes[0].key, "qos.reliability");
  EXPECT_EQ(axes[0].values, (std::vector<std::string>{"best_effort", "reliable"}));
  EXPECT_EQ(axes[1].values, (std::vector<std::string>{"4", "8"}));
  EXPECT_EQ(axes[2].key, "rates.camera_hz");
}

TEST(SweepGrid, SyntaxErrorsAreNamed) {
  EXPECT_NE(error_of([] { parse_grid(""); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([] { parse_grid("ugvs"); }).find("'ugvs' is not KEY=V1,V2"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_grid("=4"); }).find("empty key"), std::string::npos);
  EXPECT_NE(error_of([] { parse_grid("ugvs=4,,8"); }).find("ugvs: empty value"), std::string::npos);
  EXPECT_NE(error_of([] { parse_grid("ugvs=4;ugvs=8"); }).find("ugvs: given twice"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_grid("ugvs=4,4"); }).find("ugvs: value '4' given twice"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              parse_grid("a=1,2,3,4,5,6,7,8,9,10;b=1,2,3,4,5,6,7,8,9,10;c=1,2,3,4,5,6,7,8,9,10,11");
            }).find("more than 1000 cells"),
            std::string::npos);
}

TEST(SweepGrid, CellsAreTheProductFirstAxisSlowest) {
  const auto cells = enumerate_cells(parse_grid("qos.reliability=best_effort,reliable;ugvs=4,8"));
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_EQ(cells[0].values[0].second, "best_effort");
  EXPECT_EQ(cells[0].values[1].second, "4");
  EXPECT_EQ(cells[1].values[1].second, "8");
  EXPECT_EQ(cells[2].values[0].second, "reliable");
  EXPECT_EQ(cells[3].index, 4u);
  EXPECT_EQ(cells[3].name, "c04_reliability-reliable_ugvs-8");
  EXPECT_EQ(cells[3].label, "reliable n8");
  EXPECT_EQ(enumerate_cells(parse_grid("rates.camera_hz=60"))[0].label, "camera_hz60");
}

TEST(SweepScenario, QosRatesAndAnyScalarFieldAreSet) {
  scenario::Scenario s = base();
  apply_setting(s, "qos.reliability", "reliable");
  apply_setting(s, "qos.depth", "8");
  apply_setting(s, "qos.transport", "udp");
  apply_setting(s, "rates.camera_hz", "60");
  apply_setting(s, "mission.k_s", "0.5");
  apply_setting(s, "ideal_kinematics", "true");
  EXPECT_EQ(s.qos().reliability(), scenario::QosSettings::RELIABLE);
  EXPECT_EQ(s.qos().depth(), 8u);
  EXPECT_EQ(s.qos().transport(), scenario::QosSettings::UDP);
  EXPECT_TRUE(s.rates().has_camera_hz());
  EXPECT_DOUBLE_EQ(s.rates().camera_hz(), 60.0);
  EXPECT_DOUBLE_EQ(s.mission().k_s(), 0.5);
  EXPECT_TRUE(s.ideal_kinematics());
  EXPECT_EQ(scenario::participant_profile(s), "coop_udp_local");
}

TEST(SweepScenario, TransportReplacesTheScenarioProfile) {
  scenario::Scenario s = base();
  s.set_qos_profile("coop_local");
  apply_setting(s, "qos.transport", "shm");
  EXPECT_EQ(s.qos_profile(), "");
  EXPECT_EQ(scenario::participant_profile(s), "coop_shm_only");
  scenario::Scenario p = base();
  p.set_qos_profile("coop_local");
  apply_setting(p, "qos.preset", "reliable_streams");
  EXPECT_EQ(p.qos_profile(), "coop_local") << "no transport in that preset";
  apply_setting(p, "qos.preset", "udp_only");
  EXPECT_EQ(scenario::participant_profile(p), "coop_udp_local");
}

TEST(SweepScenario, UnknownKeysAndBadValuesAreNamed) {
  scenario::Scenario s = base();
  const std::string unknown = error_of([&] { apply_setting(s, "rates.camra_hz", "60"); });
  EXPECT_NE(unknown.find("unknown key 'rates.camra_hz'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("camera_hz"), std::string::npos) << unknown;  // lists the fields
  const std::string top = error_of([&] { apply_setting(s, "qso.depth", "8"); });
  EXPECT_NE(top.find("unknown key 'qso.depth'"), std::string::npos) << top;
  EXPECT_NE(top.find("ugvs, "), std::string::npos) << top;
  EXPECT_NE(error_of([&] {
              apply_setting(s, "qos.reliability", "sometimes");
            }).find("qos.reliability: 'sometimes' is not one of BEST_EFFORT, RELIABLE"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              apply_setting(s, "rates.camera_hz", "fast");
            }).find("rates.camera_hz: 'fast' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(s, "qos.depth", "-1"); }).find("qos.depth:"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(s, "ugvs", "100"); }).find("ugvs:"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(s, "obstacles", "1"); }).find("repeated"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(s, "qos", "1"); }).find("qos: is a message"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(s, "name.x", "1"); }).find("is not a message"),
            std::string::npos);
}

TEST(SweepScenario, SameTeamSizeKeepsTheScenarioUgvs) {
  scenario::Scenario s = base();
  set_team_size(s, 4);
  EXPECT_EQ(s.SerializeAsString(), base().SerializeAsString());
}

TEST(SweepScenario, LargerTeamOnACircleWithTheScenarioSpacingAndScaledTask) {
  const scenario::Scenario b = base();
  scenario::Scenario s = b;
  set_team_size(s, 8);
  ASSERT_EQ(s.ugvs_size(), 8);
  double cx = 0.0;
  double cy = 0.0;
  for (const auto& u : b.ugvs()) {
    cx += u.position_m().x() / 4;
    cy += u.position_m().y() / 4;
  }
  std::set<std::uint32_t> ids;
  std::vector<double> radii;
  for (const auto& u : s.ugvs()) {
    ids.insert(u.id());
    radii.push_back(std::hypot(u.position_m().x() - cx, u.position_m().y() - cy));
    // heading outward
    EXPECT_NEAR(std::remainder(
                    u.heading_rad() - std::atan2(u.position_m().y() - cy, u.position_m().x() - cx),
                    2 * kPi),
                0.0, 1e-9);
  }
  EXPECT_EQ(ids, (std::set<std::uint32_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  for (double r : radii) EXPECT_NEAR(r, radii[0], 1e-9);
  // Neighbours as far apart as the scenario's on average: chord 2 r0 sin(pi/4).
  double r0 = 0.0;
  for (const auto& u : b.ugvs()) {
    r0 += std::hypot(u.position_m().x() - cx, u.position_m().y() - cy) / 4;
  }
  const double chord = 2 * radii[0] * std::sin(kPi / 8);
  EXPECT_NEAR(chord, 2 * r0 * std::sin(kPi / 4), 1e-9);
  const double k = radii[0] / r0;
  EXPECT_GT(k, 1.5);
  EXPECT_NEAR(s.mission().formation_radius_m(), 0.5 * k, 1e-9);
  EXPECT_NEAR(s.uav().position_m().z(), 1.5 * k, 1e-9);
  EXPECT_NEAR(s.uav().position_m().x() - cx, (0.3 - cx) * k, 1e-9);
  // The first UGV keeps the angle of the scenario's first.
  EXPECT_NEAR(std::atan2(s.ugvs(0).position_m().y() - cy, s.ugvs(0).position_m().x() - cx),
              std::atan2(0.1 - cy, 0.6 - cx), 1e-9);
}

TEST(SweepScenario, SmallerTeamKeepsTheScale) {
  scenario::Scenario s = base();
  set_team_size(s, 2);
  EXPECT_EQ(s.ugvs_size(), 2);
  EXPECT_DOUBLE_EQ(s.mission().formation_radius_m(), 0.5);
  EXPECT_DOUBLE_EQ(s.uav().position_m().z(), 1.5);
}

TEST(SweepScenario, CellScenarioIsValidatedAndRenamed) {
  const auto cells = enumerate_cells(parse_grid("qos.depth=8,0;ugvs=6"));
  const scenario::Scenario ok = cell_scenario(base(), cells[0], "c01.txtpb");
  EXPECT_EQ(ok.name(), "base_c01");
  EXPECT_EQ(ok.ugvs_size(), 6);
  EXPECT_EQ(ok.qos().depth(), 8u);
  const std::string bad = error_of([&] { cell_scenario(base(), cells[1], "c02.txtpb"); });
  EXPECT_NE(bad.find("c02.txtpb:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("qos.depth: 0 is outside 1..256"), std::string::npos) << bad;
}

TEST(SweepScenario, CheckGridFailsBeforeAnyRunNamingTheKey) {
  EXPECT_NO_THROW(check_grid(base(), parse_grid("qos.reliability=best_effort,reliable;ugvs=4,8")));
  const std::string e = error_of([] { check_grid(base(), parse_grid("ugvs=4;rates.cam=60")); });
  EXPECT_NE(e.find("unknown key 'rates.cam'"), std::string::npos) << e;
  EXPECT_NE(e.find("cell c01"), std::string::npos) << e;
}

/// A report with the chain: camera (own origin) -> UGV command -> actuation, one per 10 ms.
latency::Report chain_report(bool with_gap) {
  latency::Collector c;
  c.set_deadline_us("coop/ugv/velocity_cmd", 50'000.0);
  const std::int64_t t0 = 1'000'000'000;
  for (int i = 0; i < 100; ++i) {
    if (with_gap && i >= 40 && i < 52) continue;  // a 130 ms hole in the commands, 12 lost
    const std::int64_t cam = t0 + i * 10'000'000LL;
    latency::SampleStamp s;
    s.sender = "sim";
    s.seq = static_cast<std::uint64_t>(i + 1);
    s.sent_ns = cam;
    s.received_ns = cam + 200'000;  // 200 us hop
    s.origin_ns = cam;
    s.origin_sender = "sim";
    s.origin_seq = s.seq;
    if (!with_gap || i < 40 || i >= 52) c.add("coop/uav/camera", s);
    latency::SampleStamp cmd = s;
    cmd.sender = "controller";
    cmd.key = "1";
    cmd.sent_ns = cam + 1'000'000;
    cmd.received_ns = cam + 1'400'000;  // 400 us hop, 1.4 ms end to end
    c.add("coop/ugv/velocity_cmd", cmd);
    latency::SampleStamp act = cmd;
    act.sender = "ugv_1";
    act.sent_ns = cam + 2'000'000;
    act.received_ns = cam + 2'500'000;  // 500 us hop, 2.5 ms end to end
    c.add("coop/sim/ugv_velocity", act);
  }
  return c.report();
}

TEST(SweepFigures, ChainHopsLossesAndDeadlineMisses) {
  CellResult r;
  fill_latency(chain_report(true), r);
  EXPECT_EQ(r.chain_topic, "coop/sim/ugv_velocity");
  ASSERT_EQ(r.hops.size(), chain_hops().size());
  EXPECT_EQ(r.hops[0].topic, "coop/uav/camera");
  EXPECT_NEAR(r.hops[0].us.p50, 200.0, 1e-6);
  EXPECT_EQ(r.hops[1].us.count, 0u);  // no estimates in this report
  EXPECT_NEAR(r.hops[3].us.p99, 400.0, 1e-6);
  EXPECT_EQ(r.hops[3].lost, 12u);
  EXPECT_EQ(r.hops[4].topic, "coop/sim/ugv_velocity");
  EXPECT_NEAR(r.chain_us.p50, 2500.0, 1e-6);
  EXPECT_EQ(r.lost, 36u);  // 12 on each of the three topics
  EXPECT_NEAR(r.loss_ratio, 36.0 / (3 * 88 + 36), 1e-12);
  // The 130 ms gap holds two expired 50 ms deadlines (at 50 and 100 ms) before the next sample.
  EXPECT_EQ(r.deadline_misses, 2u);
  CellResult clean;
  fill_latency(chain_report(false), clean);
  EXPECT_EQ(clean.deadline_misses, 0u);
  EXPECT_EQ(clean.lost, 0u);
}

TEST(SweepFigures, DeadlineMissesCountExpiredPeriodsPerStream) {
  latency::Collector c;
  c.set_deadline_us("t", 10'000.0);
  std::int64_t t = 0;
  for (std::int64_t gap : {10'000'000LL, 10'000'000LL, 25'000'000LL, 30'000'000LL}) {
    latency::SampleStamp s;
    s.sender = "w";
    s.sent_ns = t;
    s.received_ns = t;
    c.add("t", s);
    t += gap;
  }
  // gaps 10, 10, 25 ms: ceil(g / d) - 1 = 0, 0, 2
  EXPECT_EQ(c.report().find("t")->deadline_misses, 2u);
  EXPECT_DOUBLE_EQ(c.report().find("t")->deadline_us, 10'000.0);
  EXPECT_NE(latency::to_json(c.report()).find("\"deadline_misses\": 2"), std::string::npos);
}

std::vector<CellResult> two_results() {
  const auto axes = parse_grid("qos.reliability=best_effort,reliable");
  const auto cells = enumerate_cells(axes);
  std::vector<CellResult> out(2);
  for (int k = 0; k < 2; ++k) {
    out[k].cell = cells[k];
    out[k].status = "ok";
    out[k].exit_code = 0;
    fill_latency(chain_report(k == 0), out[k]);
    out[k].summary.set_records(1000);
    out[k].summary.set_ep_norm_final(1e-3 * (k + 1));
    out[k].summary.set_es_norm_final(2e-3);
    out[k].probe.ran = true;
    out[k].probe.camera_reliability = k == 0 ? "best_effort" : "reliable";
    out[k].probe.ugv_cmd_deadline_ms = 50;
    out[k].probe.ugv_oa_lease_ms = 250;
  }
  return out;
}

TEST(SweepOutput, CsvHasNamedColumnsAndOneRowPerCell) {
  const auto axes = parse_grid("qos.reliability=best_effort,reliable");
  auto results = two_results();
  CellResult failed;
  failed.cell = enumerate_cells(axes)[0];
  failed.status = "launch exit 1";
  failed.exit_code = 1;
  results.push_back(failed);
  const std::string csv = to_csv(axes, results);
  const auto lines = split(csv, '\n');
  ASSERT_EQ(lines.size(), 4u);
  const auto header = split(lines[0], ',');
  EXPECT_EQ(header, csv_columns(axes));
  EXPECT_EQ(header[2], "qos.reliability");
  for (std::size_t i = 1; i < lines.size(); ++i) {
    // trailing empty fields are kept by counting separators
    EXPECT_EQ(static_cast<std::size_t>(std::count(lines[i].begin(), lines[i].end(), ',')),
              header.size() - 1)
        << lines[i];
  }
  const auto row = split(lines[1], ',');
  const auto col = [&](const std::string& name) {
    return std::find(header.begin(), header.end(), name) - header.begin();
  };
  EXPECT_EQ(row[col("qos.reliability")], "best_effort");
  EXPECT_EQ(row[col("status")], "ok");
  EXPECT_EQ(row[col("chain_e2e_p50_us")], "2500");
  EXPECT_EQ(row[col("cmd_e2e_p50_us")], "1400");
  EXPECT_EQ(row[col("camera_hop_p50_us")], "200");
  EXPECT_EQ(row[col("ugv_cmd_lost")], "12");
  EXPECT_EQ(row[col("deadline_misses")], "2");
  EXPECT_EQ(row[col("probe_camera_reliability")], "best_effort");
  EXPECT_EQ(split(lines[2], ',')[col("probe_camera_reliability")], "reliable");
  EXPECT_EQ(split(lines[2], ',')[col("ep_final")], "0.002");
  const auto failed_row = split(lines[3] + ",", ',');
  EXPECT_EQ(failed_row[col("status")], "launch exit 1");
  EXPECT_EQ(failed_row[col("samples")], "");
}

TEST(SweepOutput, TableShowsEveryCellAndWhyOneFailed) {
  auto results = two_results();
  results[1].status = "timed out after 90 s";
  const std::string table = format_table(results);
  EXPECT_NE(table.find("best_effort"), std::string::npos) << table;
  EXPECT_NE(table.find("reliable"), std::string::npos) << table;
  EXPECT_NE(table.find("2.50"), std::string::npos) << table;  // chain p50 ms
  EXPECT_NE(table.find("cell 2 (c02_reliability-reliable): timed out after 90 s"),
            std::string::npos)
      << table;
}

TEST(SweepOutput, PlotDataMatchesTheScriptColumns) {
  const std::string data = plot_data(two_results());
  const auto lines = split(data, '\n');
  ASSERT_EQ(lines.size(), 3u);
  const std::size_t columns = split(lines[0], '\t').size();
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split(lines[i], '\t');
    EXPECT_EQ(f.size(), columns) << lines[i];
    EXPECT_EQ(f[1].find(' '), std::string::npos) << "labels without spaces";
  }
  const std::string script = plot_script("base sweep");
  for (const auto& png : plot_files()) {
    EXPECT_NE(script.find("set output '" + png + "'"), std::string::npos) << png;
  }
  // Every column the script reads exists in the data, the last one included.
  std::size_t highest = 0;
  for (std::size_t at = script.find("u 1:"); at != std::string::npos;
       at = script.find("u 1:", at + 1)) {
    highest = std::max<std::size_t>(highest, std::stoul(script.substr(at + 4)));
  }
  EXPECT_EQ(highest, columns) << script;
}

}  // namespace
}  // namespace coop::coopctl::sweep
