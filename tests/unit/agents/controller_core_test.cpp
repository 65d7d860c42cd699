#include "controller_core.hpp"

#include <gtest/gtest.h>

namespace coop::controller {
namespace {

// Four UGVs around the UAV at 1.5 m, level hover: camera frame = diag(1,-1,-1) of the world
// offsets (control.md 1.1).
EstimateInput square_estimate(double t) {
  EstimateInput e;
  e.sim_time_s = t;
  const double pts[4][2] = {{0.5, 0.1}, {-0.2, 0.5}, {-0.5, -0.2}, {0.1, -0.6}};
  for (std::uint32_t i = 0; i < 4; ++i) {
    EstimateInput::Ugv u;
    u.id = i + 1;
    u.position_c_m = {pts[i][0], -pts[i][1], 1.5};
    u.localized = true;
    e.ugvs.push_back(u);
  }
  return e;
}

control::Mission mission(control::Scheme scheme) {
  control::Mission m;
  m.scheme = scheme;
  m.k_oa_s_m = 200.0;
  return m;
}

ControllerCore make(control::Scheme scheme, const std::string& kind = "multitask") {
  ControllerCoreConfig c;
  c.team_ids = {1, 2, 3, 4};
  return ControllerCore(c, make_task_controller(kind, c.control), mission(scheme));
}

void feed_oa(ControllerCore& core, double t, const std::vector<std::uint32_t>& ids) {
  for (std::uint32_t id : ids) {
    ASSERT_TRUE(core.on_oa({id, t, 0, Eigen::Vector2d::Zero()}));
  }
}

TEST(ControllerCore, NoCycleWithoutEstimate) {
  ControllerCore core = make(control::Scheme::kScheme2);
  EXPECT_EQ(core.cycle(0.0), nullptr);
}

TEST(ControllerCore, OneCyclePerNewEstimate) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  ASSERT_TRUE(core.on_estimate(square_estimate(1.0)));
  const CycleResult* r = core.cycle(1.0);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->active.size(), 4u);
  EXPECT_EQ(r->flags & kFlagSafeCommand, 0u);
  EXPECT_GT(r->v_A_m_s.norm(), 0.0);
  EXPECT_EQ(core.cycle(1.01), nullptr) << "no new estimate, no new cycle";
}

TEST(ControllerCore, DeadUgvLeavesTheActiveSetAndTheTaskContinuesWithNMinusOne) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  ASSERT_EQ(core.cycle(1.0)->active.size(), 4u);
  feed_oa(core, 2.0, {1, 2, 3});  // UGV 4's v_oa stops arriving
  core.on_estimate(square_estimate(2.0));
  const CycleResult* r = core.cycle(2.0);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->active, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(r->flags & kFlagSafeCommand, 0u);
  ASSERT_FALSE(r->events.empty());
  EXPECT_NE(r->events[0].find("-> {1,2,3} (N = 3)"), std::string::npos) << r->events[0];
  // The dead UGV is still commanded, to stand still.
  for (const auto& [id, v] : r->ugv_commands) {
    if (id == 4) {
      EXPECT_EQ(v.norm(), 0.0);
    }
  }
}

TEST(ControllerCore, StaleEstimateGivesASafeHoldOnce) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  core.cycle(1.0);
  const CycleResult* r = core.cycle(1.5);
  ASSERT_NE(r, nullptr);
  EXPECT_NE(r->flags & kFlagStaleEstimate, 0u);
  EXPECT_NE(r->flags & kFlagSafeCommand, 0u);
  EXPECT_EQ(r->v_A_m_s.norm(), 0.0);
  EXPECT_EQ(core.cycle(1.6), nullptr) << "the safe hold is issued once, then commands expire";
}

TEST(ControllerCore, StaleGainFallsBackToSchemeOne) {
  ControllerCore core = make(control::Scheme::kScheme2Adaptive);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  const CycleResult* r = core.cycle(1.0);  // no gain ever received
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->scheme_used, control::Scheme::kScheme1);
  EXPECT_NE(r->flags & kFlagStaleGain, 0u);
  ASSERT_NE(r->output, nullptr);
  for (const auto& u : r->output->ugvs) {
    EXPECT_LT(u.v_primary_m_s.norm(), 1e-12) << "Scheme 1: the UAV alone does the primary task";
  }
  ASSERT_TRUE(core.on_gain({1.05, 0, 3.0}));
  feed_oa(core, 1.05, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.05));
  r = core.cycle(1.05);
  EXPECT_EQ(r->scheme_used, control::Scheme::kScheme2Adaptive);
  EXPECT_EQ(r->flags & kFlagStaleGain, 0u);
  ASSERT_TRUE(r->w_G_broadcast.has_value());
  EXPECT_DOUBLE_EQ(*r->w_G_broadcast, 3.0);
}

// Lockstep: whether the weighting agent's w_G of the current tick reached the controller before
// its step is a race, so the step uses the newest w_G of an earlier tick; in realtime the newest.
TEST(ControllerCore, LockstepStepUsesTheGainOfAnEarlierTickWhateverArrivedFirst) {
  for (const bool lockstep : {false, true}) {
    ControllerCoreConfig c;
    c.team_ids = {1, 2, 3, 4};
    c.gain_from_earlier_ticks = lockstep;
    ControllerCore core(c, make_task_controller("multitask", c.control),
                        mission(control::Scheme::kScheme2Adaptive));
    feed_oa(core, 1.0, {1, 2, 3, 4});
    ASSERT_TRUE(core.on_gain({0.99, 0, 2.0}));  // the previous tick's
    ASSERT_TRUE(core.on_gain({1.0, 0, 7.0}));   // this tick's, already here
    EXPECT_TRUE(core.on_gain({0.98, 0, 9.0})) << "valid, but older: it changes nothing";
    core.on_estimate(square_estimate(1.0));
    const CycleResult* r = core.cycle(1.0);
    ASSERT_NE(r, nullptr);
    ASSERT_TRUE(r->w_G_broadcast.has_value());
    EXPECT_DOUBLE_EQ(*r->w_G_broadcast, lockstep ? 2.0 : 7.0) << "lockstep " << lockstep;
    // At the next tick the sample stamped 1.0 is an earlier tick's: both modes use it.
    feed_oa(core, 1.01, {1, 2, 3, 4});
    core.on_estimate(square_estimate(1.01));
    r = core.cycle(1.01);
    ASSERT_NE(r, nullptr);
    ASSERT_TRUE(r->w_G_broadcast.has_value());
    EXPECT_DOUBLE_EQ(*r->w_G_broadcast, 7.0) << "lockstep " << lockstep;
  }
}

TEST(ControllerCore, SchemeSwitchMovesEffortBetweenUavAndUgvs) {
  ControllerCore core = make(control::Scheme::kScheme1);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  const double uav1 = core.cycle(1.0)->v_A_m_s.norm();
  ASSERT_TRUE(core.set_mission(mission(control::Scheme::kScheme2), nullptr));
  core.on_estimate(square_estimate(1.01));
  const CycleResult* r = core.cycle(1.01);
  double ugv_effort = 0.0;
  for (const auto& [id, v] : r->ugv_commands) {
    ugv_effort += v.norm();
  }
  EXPECT_LT(r->v_A_m_s.norm(), uav1);
  EXPECT_GT(ugv_effort, 0.0);
}

TEST(ControllerCore, BadInputsRejectedCountedNeverApplied) {
  ControllerCore core = make(control::Scheme::kScheme2);
  EstimateInput bad = square_estimate(1.0);
  bad.attitude.coeffs() << 0.0, 0.0, 0.0, 2.0;  // not a unit quaternion
  EXPECT_FALSE(core.on_estimate(bad));
  EXPECT_EQ(core.cycle(1.0), nullptr);
  EXPECT_FALSE(core.on_oa({1, 1.0, 0, {std::nan(""), 0.0}}));
  EXPECT_FALSE(core.on_gain({1.0, 0, 0.5}));  // w_G < 1 is impossible
  EXPECT_EQ(core.rejected(), 3u);
  control::Mission m = mission(control::Scheme::kScheme2);
  m.gamma_star = -1.0;
  std::string why;
  EXPECT_FALSE(core.set_mission(m, &why));
  EXPECT_NE(why.find("gamma_star"), std::string::npos) << why;
  EXPECT_GT(core.mission().gamma_star, 0.0);
}

TEST(ControllerCore, UnknownRobotIdIgnoredAndRemembered) {
  ControllerCore core = make(control::Scheme::kScheme2);
  EXPECT_FALSE(core.on_oa({99, 1.0, 0, Eigen::Vector2d::Zero()}));
  EXPECT_EQ(core.unknown_ids().count(99), 1u);
  EXPECT_EQ(core.rejected(), 0u);
}

TEST(ControllerCore, StaleOaDropIsLoggedWithItsReason) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  ASSERT_EQ(core.cycle(1.0)->active.size(), 4u);
  feed_oa(core, 2.0, {1, 2, 3});
  core.on_estimate(square_estimate(2.0));
  const CycleResult* r = core.cycle(2.0);
  ASSERT_EQ(r->events.size(), 1u);
  EXPECT_NE(r->events[0].find("{1,2,3,4} -> {1,2,3} (N = 3); UGV 4: v_oa stale (1.00 s"),
            std::string::npos)
      << r->events[0];
}

TEST(ControllerCore, LostLivelinessDropsTheUgvAtOnceAndItsNextSampleBringsItBack) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  ASSERT_EQ(core.cycle(1.0)->active.size(), 4u);
  // UGV 4's writer lost its liveliness: its last v_oa is only 30 ms old (far below the 0.5 s
  // sim-time rule), yet it leaves the active set in the very next cycle.
  EXPECT_TRUE(core.on_ugv_liveliness(4, false));
  EXPECT_TRUE(core.liveliness_lost(4));
  feed_oa(core, 1.03, {1, 2, 3});
  ASSERT_TRUE(core.on_estimate(square_estimate(1.03)));
  const CycleResult* r = core.cycle(1.03);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->active, (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(r->flags & kFlagSafeCommand, 0u) << "the task goes on with N - 1";
  ASSERT_EQ(r->events.size(), 1u);
  EXPECT_EQ(r->events[0],
            "active set {1,2,3,4} -> {1,2,3} (N = 3); UGV 4: liveliness lost (lease 250 ms)");
  for (const auto& [id, v] : r->ugv_commands) {
    if (id == 4) {
      EXPECT_EQ(v.norm(), 0.0) << "a dropped UGV is commanded to stand still";
    }
  }
  // Logged once: the following cycles say nothing while it stays out.
  for (int k = 1; k <= 3; ++k) {
    const double t = 1.03 + 0.03 * k;
    feed_oa(core, t, {1, 2, 3});
    core.on_estimate(square_estimate(t));
    r = core.cycle(t);
    EXPECT_EQ(r->active.size(), 3u);
    EXPECT_TRUE(r->events.empty());
  }
  // A new sample from UGV 4: alive again, back in the active set.
  feed_oa(core, 1.15, {1, 2, 3, 4});
  EXPECT_FALSE(core.liveliness_lost(4));
  core.on_estimate(square_estimate(1.15));
  r = core.cycle(1.15);
  EXPECT_EQ(r->active, (std::vector<std::uint32_t>{1, 2, 3, 4}));
  ASSERT_EQ(r->events.size(), 1u);
  EXPECT_EQ(r->events[0], "active set {1,2,3} -> {1,2,3,4} (N = 4)");
}

TEST(ControllerCore, LivelinessRegainedRestoresAndTheSimTimeRuleStillApplies) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  ASSERT_EQ(core.cycle(1.0)->active.size(), 4u);
  core.on_ugv_liveliness(2, false);
  core.on_estimate(square_estimate(1.03));
  EXPECT_EQ(core.cycle(1.03)->active, (std::vector<std::uint32_t>{1, 3, 4}));
  EXPECT_TRUE(core.on_ugv_liveliness(2, true));
  core.on_estimate(square_estimate(1.06));
  EXPECT_EQ(core.cycle(1.06)->active.size(), 4u) << "alive again and its v_oa still fresh";
  // Alive by liveliness does not override a stale v_oa.
  core.on_ugv_liveliness(3, true);
  feed_oa(core, 2.0, {1, 2, 4});
  core.on_estimate(square_estimate(2.0));
  EXPECT_EQ(core.cycle(2.0)->active, (std::vector<std::uint32_t>{1, 2, 4}));
}

TEST(ControllerCore, LivelinessOfAnUnknownIdIsIgnoredAndRemembered) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  EXPECT_FALSE(core.on_ugv_liveliness(99, false));
  EXPECT_EQ(core.unknown_ids().count(99), 1u);
  EXPECT_FALSE(core.liveliness_lost(99));
  EXPECT_EQ(core.rejected(), 0u) << "ignored, not a refusal";
  core.on_estimate(square_estimate(1.0));
  EXPECT_EQ(core.cycle(1.0)->active.size(), 4u);
}

TEST(ControllerCore, LivelinessReasonNamesTheConfiguredLease) {
  ControllerCoreConfig c;
  c.team_ids = {1, 2, 3, 4};
  c.liveliness_lease_s = 10.0;  // presence_lockstep
  ControllerCore core(c, make_task_controller("multitask", c.control),
                      mission(control::Scheme::kScheme2));
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  core.cycle(1.0);
  core.on_ugv_liveliness(1, false);
  core.on_estimate(square_estimate(1.01));
  const CycleResult* r = core.cycle(1.01);
  ASSERT_EQ(r->events.size(), 1u);
  EXPECT_NE(r->events[0].find("UGV 1: liveliness lost (lease 10 s)"), std::string::npos)
      << r->events[0];
  c.liveliness_lease_s = -1.0;
  EXPECT_THROW(ControllerCore(c, make_task_controller("multitask", c.control),
                              mission(control::Scheme::kScheme2)),
               std::invalid_argument);
}

TEST(OaWriters, MapsEachWriterToTheRobotsOfItsLatestSamples) {
  OaWriters w;
  const OaWriters::Key a{1};
  const OaWriters::Key b{2};
  const OaWriters::Key c{3};
  EXPECT_TRUE(w.robots_of(a).empty()) << "an unmapped writer maps to no robot";
  w.note_sample(a, 1);
  w.note_sample(a, 2);
  w.note_sample(a, 3);  // one writer may publish several robots
  w.note_sample(b, 4);
  w.note_sample(b, 4);
  EXPECT_EQ(w.robots_of(a), (std::vector<std::uint32_t>{1, 2, 3}));
  EXPECT_EQ(w.robots_of(b), (std::vector<std::uint32_t>{4}));
  // UGV 4's agent restarted: a new writer; the old one's late "not alive" maps to nothing.
  w.note_sample(c, 4);
  EXPECT_TRUE(w.robots_of(b).empty());
  EXPECT_EQ(w.robots_of(c), (std::vector<std::uint32_t>{4}));
}

TEST(ControllerCore, UavHoldKeepsUgvsStill) {
  ControllerCore core = make(control::Scheme::kScheme2, "uav_hold");
  feed_oa(core, 1.0, {1, 2, 3, 4});
  core.on_estimate(square_estimate(1.0));
  const CycleResult* r = core.cycle(1.0);
  ASSERT_NE(r, nullptr);
  EXPECT_GT(r->v_A_m_s.norm(), 0.0);
  for (const auto& [id, v] : r->ugv_commands) {
    EXPECT_LT(v.norm(), 1e-12);
  }
}

TEST(ControllerCore, UnknownKindNamesTheKnownOnes) {
  try {
    make_task_controller("nope", {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("multitask, uav_hold"), std::string::npos) << e.what();
  }
}

TEST(ControllerCore, InputsStampedFarPastTheLatestCycleAreRefused) {
  ControllerCore core = make(control::Scheme::kScheme2Adaptive);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  ASSERT_TRUE(core.on_estimate(square_estimate(1.0)));
  ASSERT_NE(core.cycle(1.0), nullptr);
  EXPECT_FALSE(core.on_estimate(square_estimate(1e6)));
  EXPECT_FALSE(core.on_oa({1, 1e6, 0, {0.5, 0.0}}));
  EXPECT_FALSE(core.on_gain({1e6, 0, 5.0}));
  EXPECT_EQ(core.rejected(), 3u);
  EXPECT_EQ(core.cycle(1.01), nullptr) << "no new estimate was stored";
  EXPECT_TRUE(core.on_estimate(square_estimate(1.02))) << "not latched";
}

TEST(ControllerCore, ACorruptedUgvEntryRefusesTheWholeEstimate) {
  ControllerCore core = make(control::Scheme::kScheme2);
  feed_oa(core, 1.0, {1, 2, 3, 4});
  ASSERT_TRUE(core.on_estimate(square_estimate(1.0)));
  ASSERT_EQ(core.cycle(1.0)->active.size(), 4u);
  EstimateInput bad = square_estimate(1.01);
  bad.ugvs[2].position_c_m.x() = std::nan("");
  EXPECT_FALSE(core.on_estimate(bad));
  EXPECT_EQ(core.cycle(1.01), nullptr) << "the previous estimate stays; no cycle over N - 1";
  EXPECT_EQ(core.estimates_stored(), 1u);
}

TEST(ControllerCore, AnEstimateOfOnlyUnknownRobotsIsRefused) {
  ControllerCore core = make(control::Scheme::kScheme2);
  EstimateInput e = square_estimate(1.0);
  e.ugvs.resize(1);
  e.ugvs[0].id = 99;
  EXPECT_FALSE(core.on_estimate(e));
  EXPECT_EQ(core.unknown_ids().count(99), 1u);
  EXPECT_EQ(core.cycle(1.0), nullptr) << "nothing stored";
}

TEST(ControllerCore, AbsurdButFiniteMissionsAndGainsAreRefused) {
  ControllerCore core = make(control::Scheme::kScheme2);
  control::Mission m = mission(control::Scheme::kScheme2);
  m.k_p_1_s.x() = 1e300;
  std::string why;
  EXPECT_FALSE(core.set_mission(m, &why));
  EXPECT_NE(why.find("mission.k_p_1_s"), std::string::npos) << why;
  m = mission(control::Scheme::kScheme2);
  m.formation_radius_m = 1e9;
  EXPECT_FALSE(core.set_mission(m, &why));
  EXPECT_FALSE(core.on_gain({1.0, 0, 1e12}));
  EXPECT_EQ(core.rejected(), 3u);
  EXPECT_EQ(core.mission().k_p_1_s.x(), 1.0);
}

}  // namespace
}  // namespace coop::controller
