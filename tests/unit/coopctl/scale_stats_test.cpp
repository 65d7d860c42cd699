#include "scale_stats.hpp"

#include <unistd.h>

#include <set>
#include <stdexcept>

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include "coop/scenario/scenario.hpp"

namespace scale = coop::coopctl::scale;

namespace {

scale::Endpoint endpoint(const std::string& guid, const std::string& participant,
                         const std::string& topic, bool writer, scale::EndpointQos qos = {}) {
  scale::Endpoint e;
  e.guid = guid;
  e.participant = participant;
  e.topic = topic;
  e.type = "coop::" + topic;
  e.writer = writer;
  e.qos = qos;
  return e;
}

scale::StatusSample sample(const std::string& agent, std::int64_t wall_ns, std::uint32_t mr,
                           std::uint32_t mw, std::uint32_t writers = 1, std::uint32_t readers = 1) {
  scale::StatusSample s;
  s.agent = agent;
  s.wall_ns = wall_ns;
  s.writers = writers;
  s.readers = readers;
  s.matched_readers = mr;
  s.matched_writers = mw;
  return s;
}

scale::ExpectedMatches expectation(std::uint32_t mr, std::uint32_t mw) {
  scale::ExpectedMatches e;
  e.writers = 1;
  e.readers = 1;
  e.matched_readers = mr;
  e.matched_writers = mw;
  return e;
}

}  // namespace

TEST(ProcStat, ParsesACommWithSpacesAndParentheses) {
  const auto s = scale::parse_proc_stat(
      "4242 (coop (ugv) 1) S 4200 4242 4200 0 -1 4194560 1146 0 0 0 731 129 0 0 20 0 13 0 "
      "123456 987654321 3000 18446744073709551615 1 1 0 0 0 0 0 4096 0 0 0 0 17 1 0 0 0 0 0\n");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->pid, 4242);
  EXPECT_EQ(s->comm, "coop (ugv) 1");
  EXPECT_EQ(s->ppid, 4200);
  EXPECT_EQ(s->utime_ticks, 731U);
  EXPECT_EQ(s->stime_ticks, 129U);
  EXPECT_EQ(s->threads, 13);
  EXPECT_EQ(s->start_ticks, 123456U);
}

TEST(ProcStat, RefusesTextThatIsNotAStatLine) {
  EXPECT_FALSE(scale::parse_proc_stat("").has_value());
  EXPECT_FALSE(scale::parse_proc_stat("12 (x) S 1 2").has_value());
  EXPECT_FALSE(scale::parse_proc_stat("no parentheses here at all").has_value());
}

TEST(ProcStat, ReadsThisProcess) {
  const auto s = scale::read_proc_stat(getpid());
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->pid, getpid());
  EXPECT_EQ(s->ppid, getppid());
  EXPECT_GE(scale::count_threads(getpid()), 1);
  EXPECT_EQ(static_cast<int>(scale::thread_names(getpid()).size()), scale::count_threads(getpid()));
  const scale::ProcMemory m = scale::read_proc_memory(getpid());
  EXPECT_GT(m.pss_kb, 0.0);
  EXPECT_GE(m.rss_kb, m.pss_kb);
  const auto cmd = scale::read_cmdline(getpid());
  ASSERT_FALSE(cmd.empty());
  EXPECT_NE(cmd[0].find("coop_coopctl_scale_test"), std::string::npos);
}

TEST(ProcStat, GoneProcessReadsAsAbsent) {
  // pid_max is at most 2^22: this pid cannot exist.
  EXPECT_FALSE(scale::read_proc_stat(1 << 23).has_value());
  EXPECT_EQ(scale::count_threads(1 << 23), -1);
  EXPECT_LT(scale::read_proc_memory(1 << 23).pss_kb, 0.0);
}

TEST(SmapsRollup, ReadsPssAndRss) {
  const auto m = scale::parse_smaps_rollup(
      "55d0c0000000-7ffd5e5f1000 ---p 00000000 00:00 0                          [rollup]\n"
      "Rss:               16212 kB\n"
      "Pss:                6031 kB\n"
      "Pss_Anon:           3100 kB\n"
      "Shared_Clean:      10100 kB\n");
  EXPECT_DOUBLE_EQ(m.pss_kb, 6031.0);
  EXPECT_DOUBLE_EQ(m.rss_kb, 16212.0);
  EXPECT_LT(scale::parse_smaps_rollup("nothing").pss_kb, 0.0);
}

TEST(AgentName, IsTheNameOptionElseTheExecutable) {
  EXPECT_EQ(scale::agent_name({"/b/agents/ugv/coop_ugv", "--id", "3", "--name", "ugv_3"}), "ugv_3");
  EXPECT_EQ(scale::agent_name({"/b/sim/app/coop_sim", "--name=sim"}), "sim");
  EXPECT_EQ(scale::agent_name({"/b/agents/coopctl/coopctl", "launch", "x.txtpb"}), "coopctl");
  EXPECT_EQ(scale::agent_name({}), "");
}

TEST(Descendants, FollowsTheWholeTree) {
  const std::vector<std::pair<pid_t, pid_t>> procs = {{1, 0},   {10, 1}, {11, 10}, {12, 10},
                                                      {13, 12}, {20, 1}, {21, 20}};
  EXPECT_EQ(scale::descendants(10, procs), (std::vector<pid_t>{11, 12, 13}));
  EXPECT_EQ(scale::descendants(13, procs), std::vector<pid_t>{});
  EXPECT_EQ(scale::descendants(1, procs).size(), 6U);
}

TEST(Compatible, FollowsRequestedOffered) {
  scale::EndpointQos best_effort;
  scale::EndpointQos reliable;
  reliable.reliable = true;
  EXPECT_TRUE(scale::compatible(best_effort, best_effort));
  EXPECT_TRUE(scale::compatible(reliable, best_effort));
  EXPECT_FALSE(scale::compatible(best_effort, reliable));

  scale::EndpointQos latched = reliable;
  latched.durability = 1;
  EXPECT_TRUE(scale::compatible(latched, reliable));
  EXPECT_FALSE(scale::compatible(reliable, latched));

  scale::EndpointQos exclusive;
  exclusive.exclusive = true;
  EXPECT_FALSE(scale::compatible(exclusive, best_effort));
  EXPECT_FALSE(scale::compatible(best_effort, exclusive));
  EXPECT_TRUE(scale::compatible(exclusive, exclusive));
}

TEST(Compatible, LeaseAndDeadlineMustNotBeLongerThanRequested) {
  scale::EndpointQos w;
  w.liveliness = 2;
  w.lease_s = 0.25;
  w.deadline_s = 0.05;
  scale::EndpointQos r = w;
  EXPECT_TRUE(scale::compatible(w, r));
  r.lease_s = 0.1;  // the reader wants to hear more often than the writer promises
  EXPECT_FALSE(scale::compatible(w, r));
  r.lease_s = -1.0;  // infinite: anything does
  EXPECT_TRUE(scale::compatible(w, r));
  r.deadline_s = 0.02;
  EXPECT_FALSE(scale::compatible(w, r));
  r.deadline_s = -1.0;
  EXPECT_TRUE(scale::compatible(w, r));
  scale::EndpointQos no_deadline = w;
  no_deadline.deadline_s = -1.0;
  scale::EndpointQos wants_deadline = w;
  EXPECT_FALSE(scale::compatible(no_deadline, wants_deadline));
  scale::EndpointQos automatic = w;
  automatic.liveliness = 0;
  EXPECT_FALSE(scale::compatible(automatic, w));  // the reader wants manual-by-topic
}

TEST(ExpectedMatches, CountsEveryCompatiblePairOnceFromBothSides) {
  scale::EndpointQos reliable;
  reliable.reliable = true;
  const std::vector<scale::Endpoint> all = {
      // sim: writes clock, reads commands
      endpoint("s1", "sim", "clock", true), endpoint("s2", "sim", "cmd", false),
      // ugv: reads clock, writes commands; its own command reader matches its writer
      endpoint("u1", "ugv", "clock", false), endpoint("u2", "ugv", "cmd", true),
      endpoint("u3", "ugv", "cmd", false),
      // a reliable reader of the best-effort clock: no match
      endpoint("m1", "monitor", "clock", false, reliable),
      // announced twice: counted once
      endpoint("u1", "ugv", "clock", false)};
  const auto m = scale::expected_matches(all);
  ASSERT_EQ(m.size(), 3U);
  EXPECT_EQ(m.at("sim").writers, 1U);
  EXPECT_EQ(m.at("sim").readers, 1U);
  EXPECT_EQ(m.at("sim").matched_readers, 1U);  // ugv's clock reader
  EXPECT_EQ(m.at("sim").matched_writers, 1U);  // ugv's command writer
  EXPECT_EQ(m.at("sim").incompatible, 1U);     // the monitor
  EXPECT_EQ(m.at("ugv").writers, 1U);
  EXPECT_EQ(m.at("ugv").readers, 2U);
  EXPECT_EQ(m.at("ugv").matched_readers, 2U);  // sim's and its own command reader
  EXPECT_EQ(m.at("ugv").matched_writers, 2U);  // sim's clock, its own command writer
  EXPECT_EQ(m.at("monitor").matched_writers, 0U);
  EXPECT_EQ(m.at("monitor").incompatible, 1U);
}

TEST(ExpectedMatches, SameTopicDifferentTypeDoesNotMatch) {
  auto w = endpoint("w", "a", "t", true);
  auto r = endpoint("r", "b", "t", false);
  r.type = "other::Type";
  const auto m = scale::expected_matches({w, r});
  EXPECT_EQ(m.at("a").matched_readers, 0U);
  EXPECT_EQ(m.at("b").matched_writers, 0U);
}

TEST(Discovery, TeamTimeIsTheLastAgentsFirstCompleteReport) {
  const std::int64_t t0 = 1'000'000'000;
  const std::map<std::string, scale::ExpectedMatches> expected = {{"a", expectation(2, 1)},
                                                                  {"b", expectation(1, 1)}};
  const std::vector<scale::StatusSample> samples = {
      sample("b", t0 + 900'000'000, 1, 1),  // out of order: sorted by time
      sample("a", t0 + 200'000'000, 0, 0),  sample("a", t0 + 400'000'000, 1, 1),
      sample("a", t0 + 700'000'000, 2, 1),  sample("b", t0 + 300'000'000, 1, 0),
      sample("a", t0 + 1'500'000'000, 2, 1)};
  const auto d = scale::discovery(expected, samples, t0);
  EXPECT_TRUE(d.complete);
  EXPECT_NEAR(d.time_s, 0.9, 1e-9);
  EXPECT_EQ(d.last_agent, "b");
  ASSERT_EQ(d.agents.size(), 2U);
  EXPECT_NEAR(d.agents[0].complete_s, 0.7, 1e-9);
  EXPECT_EQ(d.agents[0].last.wall_ns, t0 + 1'500'000'000);
}

TEST(Discovery, ALostMatchRestartsTheAgentsClock) {
  const std::int64_t t0 = 0;
  const std::map<std::string, scale::ExpectedMatches> expected = {{"a", expectation(1, 1)}};
  const auto d = scale::discovery(expected,
                                  {sample("a", 100, 1, 1), sample("a", 200, 0, 1),
                                   sample("a", 300, 1, 1), sample("a", 400, 1, 1)},
                                  t0);
  EXPECT_TRUE(d.complete);
  EXPECT_EQ(d.agents[0].complete_ns, 300);
}

TEST(Discovery, IncompleteWhenAnAgentIsShortOrSilent) {
  const std::map<std::string, scale::ExpectedMatches> expected = {{"a", expectation(1, 1)},
                                                                  {"b", expectation(1, 1)}};
  const auto d = scale::discovery(expected, {sample("a", 100, 1, 1), sample("a", 200, 1, 0)}, 0);
  EXPECT_FALSE(d.complete);
  EXPECT_FALSE(d.agents[0].complete);
  EXPECT_TRUE(d.agents[0].reported);
  EXPECT_FALSE(d.agents[1].reported);
  EXPECT_FALSE(scale::discovery({}, {}, 0).complete);
}

TEST(Discovery, EndpointCountsMustMatchToo) {
  const std::map<std::string, scale::ExpectedMatches> expected = {{"a", expectation(1, 1)}};
  // Same matches, but a writer more than the team graph knows of: not the final state.
  EXPECT_FALSE(scale::discovery(expected, {sample("a", 100, 1, 1, 2, 1)}, 0).complete);
}

TEST(NominalRate, FollowsTheScenarioAndItsKinematics) {
  coop::scenario::Scenario s;
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/uav/camera", s), 30.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/encoders", s), 100.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/uav/imu", s), 200.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/velocity_cmd", s), 30.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/uav/rotor_cmd", s), 250.0);
  EXPECT_FALSE(scale::nominal_rate_hz("coop/sim/ugv_velocity", s).has_value());
  EXPECT_FALSE(scale::nominal_rate_hz("coop/mission", s).has_value());
  EXPECT_FALSE(scale::nominal_rate_hz("coop/sim/step_done", s).has_value());
  s.mutable_rates()->set_camera_hz(60.0);
  s.mutable_rates()->set_encoder_hz(50.0);
  s.set_ideal_kinematics(true);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/localizer/estimates", s), 60.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/uav/velocity_cmd", s), 60.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/odometry", s), 50.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/ugv_velocity", s), 100.0);
  EXPECT_FALSE(scale::nominal_rate_hz("coop/ugv/wheel_cmd", s).has_value());
}

TEST(NominalRate, ClockFollowsClockHzInRealTimeOnlyAndNeverBeatsTheTick) {
  coop::scenario::Scenario s;
  s.set_time_mode(coop::scenario::REALTIME);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/clock", s), 100.0);
  s.mutable_rates()->set_clock_hz(20.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/clock", s), 20.0);
  s.mutable_rates()->set_clock_hz(500.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/clock", s), 100.0);
  s.mutable_rates()->set_clock_hz(20.0);
  s.set_time_mode(coop::scenario::LOCKSTEP);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/clock", s), 100.0) << "the tick";
}

TEST(ScaleScenario, GivesNUgvsInRealTimeThatValidate) {
  const auto base = coop::scenario::load_scenario_file(
      std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim2.txtpb");
  for (const int n : {1, 4, 30, 64}) {
    auto s = scale::scale_scenario(base, n);
    EXPECT_EQ(s.ugvs_size(), n);
    EXPECT_EQ(s.time_mode(), coop::scenario::REALTIME);
    EXPECT_EQ(s.name(), base.name() + "_n" + std::to_string(n));
    std::set<std::uint32_t> ids;
    for (const auto& u : s.ugvs()) ids.insert(u.id());
    EXPECT_EQ(ids.size(), static_cast<std::size_t>(n));
    EXPECT_EQ(*ids.begin(), 1U);
    EXPECT_EQ(*ids.rbegin(), static_cast<std::uint32_t>(n));
    std::string text;
    google::protobuf::TextFormat::PrintToString(s, &text);
    EXPECT_NO_THROW(coop::scenario::parse_scenario(text, "scale n=" + std::to_string(n)));
  }
  EXPECT_THROW(scale::scale_scenario(base, 0), std::invalid_argument);
  EXPECT_THROW(scale::scale_scenario(base, 65), std::invalid_argument);
}

// The shipped large-team scenario (coopctl scale --base): its rates survive the team-size rule,
// and the nominal rates the figures are judged against follow them.
TEST(ScaleScenario, LargeTeamKeepsItsRatesAtEverySize) {
  const auto base = coop::scenario::load_scenario_file(
      std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/large_team.txtpb");
  const auto s = scale::scale_scenario(base, 30);
  EXPECT_EQ(s.ugvs_size(), 30);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/encoders", s), 50.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/odometry", s), 50.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/oa", s), 30.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/sim/clock", s), 50.0);
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/ugv/wheel_cmd", s), 100.0) << "loops keep theirs";
  EXPECT_DOUBLE_EQ(*scale::nominal_rate_hz("coop/uav/imu", s), 200.0);
}

TEST(ScaleScenario, DropsTheFaultSchedule) {
  coop::scenario::Scenario base = coop::scenario::load_scenario_file(
      std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim2.txtpb");
  base.add_faults()->set_target("ugv:1");
  base.mutable_campaign()->set_events(3);
  const auto s = scale::scale_scenario(base, 4);
  EXPECT_EQ(s.faults_size(), 0);
  EXPECT_FALSE(s.has_campaign());
}

TEST(CheckStream, HoldsOnlyWithEveryStreamNearNominalAndNothingLost) {
  EXPECT_TRUE(scale::check_stream("t", 100.0, 2, {99.0, 95.0}, 400, 0).holds);
  EXPECT_FALSE(scale::check_stream("t", 100.0, 2, {99.0, 85.0}, 400, 0).holds);  // slow stream
  EXPECT_FALSE(scale::check_stream("t", 100.0, 3, {99.0, 99.0}, 400, 0).holds);  // one missing
  EXPECT_FALSE(scale::check_stream("t", 100.0, 2, {99.0, 99.0}, 400, 1).holds);  // a loss
  EXPECT_FALSE(scale::check_stream("t", 100.0, 1, {}, 0, 0).holds);
  const auto c = scale::check_stream("t", 100.0, 2, {120.0, 90.0}, 400, 0);
  EXPECT_DOUBLE_EQ(c.min_rate_hz, 90.0);
  EXPECT_DOUBLE_EQ(c.mean_rate_hz, 105.0);
}

TEST(Roles, SummarizeMemoryThreadsAndCpuPerRole) {
  std::vector<scale::ProcessFigures> p(4);
  p[0] = {"ugv_1", "ugv", 1, true, 6.0, 15.0, 9, 1.0, 0.0};
  p[1] = {"ugv_2", "ugv", 2, true, 8.0, 16.0, 11, 3.0};
  p[2] = {"sim", "sim", 3, true, 10.0, 20.0, 12, 5.0};
  p[3] = {"gone", "ugv", 4, false, 0.0, 0.0, 0, 0.0};
  const auto r = scale::summarize_roles(p, 10.0);
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(r[0].role, "ugv");
  EXPECT_EQ(r[0].processes, 2);
  EXPECT_DOUBLE_EQ(r[0].pss_mb_mean, 7.0);
  EXPECT_DOUBLE_EQ(r[0].pss_mb_max, 8.0);
  EXPECT_EQ(r[0].threads_min, 9);
  EXPECT_EQ(r[0].threads_max, 11);
  EXPECT_DOUBLE_EQ(r[0].cpu_pct_mean, 20.0);
  EXPECT_DOUBLE_EQ(r[1].cpu_pct_mean, 50.0);
}

TEST(Sizes, ParseAndRefuse) {
  EXPECT_EQ(scale::parse_sizes("4,10,30,50"), (std::vector<int>{4, 10, 30, 50}));
  EXPECT_THROW(scale::parse_sizes(""), std::invalid_argument);
  EXPECT_THROW(scale::parse_sizes("4,,10"), std::invalid_argument);
  EXPECT_THROW(scale::parse_sizes("4,x"), std::invalid_argument);
  EXPECT_THROW(scale::parse_sizes("0"), std::invalid_argument);
  EXPECT_THROW(scale::parse_sizes("65"), std::invalid_argument);
  EXPECT_THROW(scale::parse_sizes("3.5"), std::invalid_argument);
}

TEST(Output, TableAndJsonCarryTheFigures) {
  scale::ScaleRun r;
  r.ugvs = 4;
  r.expected_agents = 10;
  r.agents_found = 10;
  r.processes = 12;
  r.discovery.complete = true;
  r.discovery.time_s = 1.234;
  r.discovery.last_agent = "ugv_3";
  r.process_figures = {{"ugv_1", "ugv", 7, true, 6.5, 15.0, 10, 0.5}};
  r.roles = scale::summarize_roles(r.process_figures, 10.0);
  r.window_s = 10.0;
  r.cpu_team_pct = 21.5;
  r.streams = {scale::check_stream("coop/uav/camera", 30.0, 1, {12.0}, 120, 3)};
  r.lost = 3;
  r.lost_whole_run = 7;
  r.notes = {"a \"quoted\" note"};
  r.sim_chain_samples = 4000;
  r.sim_chain_p50_us = 512.0;
  r.sim_chain_p99_us = 1430.0;
  const std::string table = scale::format_table({r});
  EXPECT_NE(table.find("512 / 1430"), std::string::npos) << table;  // the simulator's figure
  EXPECT_NE(table.find("received by the simulator (first derived, per robot, whole run): p50 512 "
                       "us p99 1430 us (4000)"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("1.234 s"), std::string::npos);
  EXPECT_NE(table.find("ugv_3"), std::string::npos);
  EXPECT_NE(table.find("coop/uav/camera"), std::string::npos);  // the stream that fell short
  EXPECT_NE(table.find("3 sample(s) lost; over the whole recording (start-up and stop "
                       "included) 7"),
            std::string::npos)
      << table;
  const std::string json = scale::to_json({r}, "2 cores");
  EXPECT_NE(json.find("\"time_s\": 1.234"), std::string::npos);
  EXPECT_NE(json.find("\"cpu_team_pct\": 21.5"), std::string::npos);
  EXPECT_NE(json.find("\"pss_mb\": 6.5"), std::string::npos);
  EXPECT_NE(json.find("\"holds\": false"), std::string::npos);
  EXPECT_NE(json.find("\"lost\": 3, \"lost_whole_run\": 7"), std::string::npos) << json;
  EXPECT_NE(json.find("a \\\"quoted\\\" note"), std::string::npos);
  EXPECT_NE(json.find("\"sim_samples\": 4000, \"sim_p50_us\": 512, \"sim_p99_us\": 1430"),
            std::string::npos)
      << json;
}

TEST(SimChain, TheSimulatorsLastChainLineIsParsed) {
  const std::string log =
      "[info] world: 4 UGV(s)\n"
      "[info] chain camera -> UGV command received by the simulator (first per frame and robot, "
      "whole run): n 10 p50 900 p90 1000 p99 1100 max 1200 us\n"
      "[info] chain camera -> UGV command received by the simulator (first per frame and robot, "
      "whole run): n 4003 p50 498 p90 870 p99 1380 max 2950 us\n"
      "[info] stopped (exit code 0)\n";
  std::uint64_t n = 0;
  double p50 = 0.0;
  double p99 = 0.0;
  ASSERT_TRUE(scale::parse_sim_chain(log, n, p50, p99));
  EXPECT_EQ(n, 4003U);
  EXPECT_DOUBLE_EQ(p50, 498.0);
  EXPECT_DOUBLE_EQ(p99, 1380.0);
  EXPECT_FALSE(scale::parse_sim_chain("[info] stopped (exit code 0)\n", n, p50, p99));
  EXPECT_FALSE(scale::parse_sim_chain(
      "chain camera -> UGV command received by the simulator: n x\n", n, p50, p99));
}
