#include "coop/runtime/sim_clock_estimate.hpp"

#include <cstdint>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

constexpr std::int64_t kMs = 1000000;

/// Feeds samples every `period_ms` of wall time, each `sim_step_s` of sim time apart.
void feed(SimClockEstimate& c, double& sim_s, std::int64_t& wall_ns, int samples, int period_ms,
          double sim_step_s, double tick_s) {
  for (int i = 0; i < samples; ++i) {
    sim_s += sim_step_s;
    wall_ns += period_ms * kMs;
    c.on_sample(sim_s, tick_s, wall_ns);
  }
}

TEST(SimClockEstimate, UnknownUntilTheFirstSample) {
  SimClockEstimate c;
  EXPECT_FALSE(c.known());
  EXPECT_EQ(c.last_sim_s(), -1.0);
  EXPECT_EQ(c.at(123 * kMs), 0.0);
}

TEST(SimClockEstimate, EveryTickClockCarriesOnForAtMostTwoTicks) {
  SimClockEstimate c;
  c.on_sample(1.0, 0.01, 1000 * kMs);
  EXPECT_DOUBLE_EQ(c.at(1000 * kMs), 1.0);
  EXPECT_NEAR(c.at(1005 * kMs), 1.005, 1e-9);
  EXPECT_NEAR(c.at(1500 * kMs), 1.02, 1e-9) << "a stalled simulator is not run ahead of";
  EXPECT_DOUBLE_EQ(c.at(900 * kMs), 1.0) << "never before the last sample";
}

TEST(SimClockEstimate, DecimatedClockIsInterpolatedOverItsOwnPeriod) {
  SimClockEstimate c;
  double sim = 0.0;
  std::int64_t wall = 0;
  feed(c, sim, wall, 20, 50, 0.05, 0.01);  // 20 Hz clock of a 100 Hz simulator
  EXPECT_NEAR(c.period_s(), 0.05, 1e-12);
  EXPECT_NEAR(c.pace(), 1.0, 1e-9);
  EXPECT_NEAR(c.at(wall + 30 * kMs), sim + 0.03, 1e-9) << "between samples: wall time";
  EXPECT_NEAR(c.at(wall + 500 * kMs), sim + 0.06, 1e-9) << "a clock period and a tick at most";
}

TEST(SimClockEstimate, FollowsASlowerSimulatorSoItsTimeNeverGoesBack) {
  SimClockEstimate c;
  double sim = 0.0;
  std::int64_t wall = 0;
  // Half real time: 0.05 s of sim time every 100 ms.
  feed(c, sim, wall, 20, 100, 0.05, 0.01);
  EXPECT_NEAR(c.pace(), 0.5, 1e-9);
  const double just_before_next = c.at(wall + 99 * kMs);
  EXPECT_LT(just_before_next, sim + 0.05) << "the next sample's time is not overtaken";
  EXPECT_NEAR(just_before_next, sim + 0.0495, 1e-9);
}

TEST(SimClockEstimate, JitteredArrivalsStillGiveThePace) {
  SimClockEstimate c;
  double sim = 0.0;
  for (int i = 0; i < 40; ++i) {  // 20 Hz with +-4 ms arrival jitter
    sim += 0.05;
    const std::int64_t jitter = (i % 2 == 0 ? 4 : -4) * kMs;
    c.on_sample(sim, 0.01, (i + 1) * 50 * kMs + jitter);
  }
  EXPECT_NEAR(c.pace(), 1.0, 0.04);
}

TEST(SimClockEstimate, NowNeverGoesBackWhenASampleComesLate) {
  SimClockEstimate c;
  double sim = 0.0;
  std::int64_t wall = 0;
  feed(c, sim, wall, 20, 50, 0.05, 0.01);
  const double ahead = c.now(wall + 58 * kMs);  // the next sample is 8 ms late
  EXPECT_NEAR(ahead, sim + 0.058, 1e-9);
  c.on_sample(sim + 0.05, 0.01, wall + 60 * kMs);
  EXPECT_LT(c.at(wall + 60 * kMs), ahead) << "the estimate alone would go back";
  EXPECT_DOUBLE_EQ(c.now(wall + 60 * kMs), ahead) << "now() holds";
  EXPECT_GT(c.now(wall + 70 * kMs), ahead) << "and goes on once the estimate passes it";
}

TEST(SimClockEstimate, ARestartedSimulatorIsFollowedAtOnce) {
  SimClockEstimate c;
  double sim = 0.0;
  std::int64_t wall = 0;
  feed(c, sim, wall, 20, 50, 0.05, 0.01);
  wall += 50 * kMs;
  EXPECT_GT(c.now(wall), 0.9);
  c.on_sample(0.01, 0.01, wall);  // a new simulator starts from 0
  EXPECT_DOUBLE_EQ(c.last_sim_s(), 0.01);
  EXPECT_NEAR(c.at(wall + 10 * kMs), 0.02, 1e-9);
  EXPECT_NEAR(c.now(wall + 10 * kMs), 0.02, 1e-9) << "not held at the old simulator's time";
}

}  // namespace
}  // namespace coop::runtime
