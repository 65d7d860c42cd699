// coopctl faults: each fault judged from the recorded task status, agent status and events.
#include "campaign.hpp"

#include <gtest/gtest.h>

namespace coop::coopctl {
namespace {

/// 20 s of task status at 10 Hz over UGVs 1-4; `shape(t, sample)` edits each sample.
template <class Shape>
RunSeries series(Shape shape) {
  RunSeries r;
  for (int i = 0; i <= 200; ++i) {
    TaskSample x;
    x.t = 0.1 * i;
    x.e_p_norm = 0.005;
    x.active = 4;
    for (std::uint32_t id = 1; id <= 4; ++id) x.ugv_speed[id] = 0.1;
    shape(x.t, x);
    x.active = static_cast<std::uint32_t>(x.ugv_speed.size());
    r.task.push_back(x);
  }
  r.truth.push_back({});
  return r;
}

TEST(Campaign, AUgvFaultIsDetectedWhenDroppedAndRecoveredWhenBackAndConverged) {
  const RunSeries run = series([](double t, TaskSample& x) {
    if (t >= 5.25 && t < 8.0) x.ugv_speed.erase(3);                // dropped 0.25 s after
    if (t >= 5.25 && t < 9.0) x.e_p_norm = t < 8.0 ? 0.08 : 0.05;  // back at 8 s, converged at 9
  });
  const auto c = judge_campaign(run, {{5.0, "fault", "ugv_3", "SIGKILL to pid 1"}}, {});
  ASSERT_EQ(c.faults.size(), 1u);
  const FaultOutcome& f = c.faults[0];
  EXPECT_EQ(f.signal, "SIGKILL");
  EXPECT_TRUE(f.detected);
  EXPECT_NEAR(f.detection_s, 0.3, 1e-9);  // the first sample without UGV 3 (t = 5.3)
  EXPECT_TRUE(f.recovered);
  EXPECT_NEAR(f.recovery_s, 4.0, 1e-9);  // UGV 3 back and |e_p| under 0.02 at t = 9.0
  EXPECT_NEAR(f.max_ep, 0.08, 1e-12);
  EXPECT_EQ(c.collisions, 0);
}

TEST(Campaign, AFaultNobodyNoticesIsNotDetected) {
  const RunSeries run = series([](double, TaskSample&) {});
  const auto c = judge_campaign(run, {{5.0, "fault", "localizer", "SIGKILL to pid 1"}}, {});
  ASSERT_EQ(c.faults.size(), 1u);
  EXPECT_FALSE(c.faults[0].detected);
  EXPECT_FALSE(c.faults[0].recovered);
}

TEST(Campaign, LocalizerLossIsASafeHoldAndContinuationsAreNotFaults) {
  const RunSeries run = series([](double t, TaskSample& x) {
    if (t >= 5.2 && t < 7.0) x.flags = 1 | 16;  // safe command, stale estimate
  });
  const auto c = judge_campaign(run,
                                {{5.0, "fault", "localizer", "SIGKILL to pid 1"},
                                 {6.0, "fault", "ugv_1", "SIGCONT (end of the injected stop)"},
                                 {6.5, "note", "ugv", "request 1 refused"}},
                                {});
  ASSERT_EQ(c.faults.size(), 1u) << "SIGCONT and refused requests are not faults";
  EXPECT_NEAR(c.faults[0].detection_s, 0.2, 1e-9);
  EXPECT_NEAR(c.faults[0].recovery_s, 2.0, 1e-9);
}

TEST(Campaign, ALockstepRestartWithinTheStallIsDetectedByTheSimulator) {
  // Lockstep: the world waits for the killed agent, so no sim time passes and the task status
  // never shows the loss; the simulator reports the new process that acknowledges the ticks.
  const RunSeries run = series([](double, TaskSample&) {});
  const auto c = judge_campaign(
      run,
      {{5.0, "fault", "ugv_2", "SIGKILL to pid 1"},
       {5.0, "lockstep", "ugv_2", "replaced: a new process acknowledges its ticks (StepDone 0)"},
       {9.0, "fault", "localizer", "SIGKILL to pid 2"},
       {9.0, "lockstep", "localizer", "is back: acknowledged tick 900, waited for again"}},
      {});
  ASSERT_EQ(c.faults.size(), 2u);
  EXPECT_TRUE(c.faults[0].detected);
  EXPECT_NEAR(c.faults[0].detection_s, 0.0, 1e-12);
  EXPECT_TRUE(c.faults[0].recovered);
  EXPECT_NE(c.faults[0].detection_rule.find("lockstep"), std::string::npos);
  EXPECT_FALSE(c.faults[1].detected) << "rejoining is not a detection";
}

TEST(Campaign, ALockstepDropCountsOnlyForItsTarget) {
  const RunSeries run = series([](double, TaskSample&) {});
  const auto c = judge_campaign(run,
                                {{5.0, "fault", "uav", "SIGSTOP to pid 1"},
                                 {5.0, "lockstep", "ugv_1", "dropped: no StepDone for tick 500"}},
                                {});
  ASSERT_EQ(c.faults.size(), 1u);
  EXPECT_FALSE(c.faults[0].detected);
}

TEST(Campaign, CollisionsCountContactOnsets) {
  RunSeries run = series([](double, TaskSample&) {});
  run.truth.clear();
  for (bool contact : {false, true, true, false, true}) {
    TruthSample t;
    t.contact = contact;
    run.truth.push_back(t);
  }
  EXPECT_EQ(judge_campaign(run, {}, {}).collisions, 2);
}

TEST(Campaign, TableAndJsonCarryTheTotals) {
  CampaignOutcome c;
  FaultOutcome f;
  f.at_s = 5.0;
  f.target = "ugv_1";
  f.signal = "SIGKILL";
  f.detected = true;
  f.detection_s = 0.25;
  f.recovered = true;
  f.recovery_s = 3.0;
  f.max_ep = 0.07;
  c.faults = {f};
  c.recording_finished = true;
  const std::string table = campaign_table(c);
  EXPECT_NE(table.find("faults 1, detected 1 (p50 0.250 s"), std::string::npos) << table;
  const std::string json = campaign_json(c);
  EXPECT_NE(json.find("\"detected\": 1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"recovery_p50_s\": 3"), std::string::npos) << json;
}

}  // namespace
}  // namespace coop::coopctl
