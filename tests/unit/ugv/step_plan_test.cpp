// StepPlan: in real time a UGV agent's full step follows its encoder samples, the loop's tick
// only fills in for missing ones, and a cycle writes one wheel command unless a velocity command
// arrives.
#include "step_plan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace coop::ugv {
namespace {

constexpr double kPeriodS = 0.01;  // 100 Hz loop

TEST(StepPlan, EncoderSamplesAtTheLoopRateRunEveryFullStepAndTheTicksNone) {
  StepPlan plan(100.0);
  int encoder_steps = 0;
  int tick_steps = 0;
  int wheels = 0;
  for (int k = 0; k < 100; ++k) {
    // encoders in the simulator's step, the tick at an unrelated phase
    const auto e = plan.on_encoders(k * kPeriodS + 0.0004, k * kPeriodS + 0.0004);
    encoder_steps += e.run;
    wheels += e.wheels;
    const auto t = plan.on_tick(k * kPeriodS + 0.0063);
    tick_steps += t.run;
    wheels += t.wheels;
  }
  EXPECT_EQ(encoder_steps, 100);
  EXPECT_EQ(tick_steps, 0);
  EXPECT_EQ(wheels, 100);
}

TEST(StepPlan, TheTickStepsWhenNoEncoderSampleCameSinceThePreviousTick) {
  StepPlan plan(100.0);
  EXPECT_TRUE(plan.on_tick(0.000).run);  // nothing yet: the tick steps (the driver waits)
  EXPECT_TRUE(plan.on_encoders(0.006, 0.006).run);
  EXPECT_FALSE(plan.on_tick(0.010).run);
  // encoders stop (stale): every tick steps, so the driver can stop the robot
  for (int k = 2; k < 10; ++k) {
    const auto t = plan.on_tick(k * kPeriodS);
    EXPECT_TRUE(t.run) << k;
    EXPECT_TRUE(t.wheels) << k;
  }
}

TEST(StepPlan, EncodersAtHalfTheLoopRateLeaveEveryOtherCycleToTheTick) {
  StepPlan plan(100.0);
  int steps = 0;
  for (int k = 0; k < 100; ++k) {
    if (k % 2 == 0) {
      steps += plan.on_encoders(k * kPeriodS + 0.001, k * kPeriodS + 0.001).run;
    }
    steps += plan.on_tick(k * kPeriodS + 0.005).run;
  }
  EXPECT_EQ(steps, 100);  // still one full step per loop period
}

TEST(StepPlan, EncodersFasterThanTheLoopStepAtMostEveryHalfPeriod) {
  StepPlan plan(100.0);
  int steps = 0;
  for (int k = 0; k < 400; ++k) {  // 400 Hz encoders for 1 s
    steps += plan.on_encoders(k * 0.0025, k * 0.0025).run;
  }
  EXPECT_EQ(steps, 200);
}

TEST(StepPlan, ACommandStepTakesTheNextFullStepsWheelCommand) {
  StepPlan plan(100.0);
  EXPECT_TRUE(plan.on_encoders(0.000, 0.000).wheels);
  plan.on_command_step();  // wrote the wheels at 0.004
  const auto e = plan.on_encoders(0.010, 0.010);
  EXPECT_TRUE(e.run);      // odometry, v_oa and the state still go out
  EXPECT_FALSE(e.wheels);  // the command step's wheels are 6 ms old
  EXPECT_TRUE(plan.on_encoders(0.020, 0.020).wheels);
  // the same when the tick runs the full step
  plan.on_command_step();
  const auto t = plan.on_tick(0.025);  // an encoder step ran since the last tick: no step
  EXPECT_FALSE(t.run);
  const auto t2 = plan.on_tick(0.035);
  EXPECT_TRUE(t2.run);
  EXPECT_FALSE(t2.wheels);
  EXPECT_TRUE(plan.on_tick(0.045).wheels);
}

// Encoders at the loop rate cover it: a covered tick lets the loop leave out its next 4 ticks.
// The encoders stop: the first tick that runs after them is still covered (by the samples during
// its skipped ticks) but leaves nothing out, and from the next one on every tick steps, so the
// driver still sees the stale encoders within its timeout.
TEST(StepPlan, CoveredTicksAreLeftOutUntilTheEncodersStop) {
  StepPlan plan(100.0, 4);
  int steps = 0;
  int ticks_run = 0;
  unsigned skip = 0;
  for (int k = 0; k < 100; ++k) {
    steps += plan.on_encoders(k * kPeriodS + 0.0004, k * kPeriodS + 0.0004).run;
    if (skip > 0) {
      --skip;
      continue;
    }
    ++ticks_run;
    steps += plan.on_tick(k * kPeriodS + 0.0063).run;
    skip = plan.idle_ticks();
  }
  EXPECT_EQ(steps, 100);     // every one from the encoders
  EXPECT_EQ(ticks_run, 21);  // ticks 0 and 1 (no gap known yet at 0), then one in five
  // The encoders stop after 0.9904 s.
  std::vector<int> stepped;
  for (int k = 100; k < 112; ++k) {
    if (skip > 0) {
      --skip;
      continue;
    }
    if (plan.on_tick(k * kPeriodS + 0.0063).run) {
      stepped.push_back(k);
    }
    skip = plan.idle_ticks();
    EXPECT_EQ(skip, 0u) << k;
  }
  EXPECT_EQ(stepped, (std::vector<int>{102, 103, 104, 105, 106, 107, 108, 109, 110, 111}));
}

// A loaded machine delays every other encoder sample by 8 ms, so samples arrive in pairs 2.5 ms
// apart. Spaced by their own times (10 ms), every one still steps, also while the loop leaves
// its idle ticks out (by arrival times, every other one was refused and the ticks filled in).
TEST(StepPlan, BunchedEncoderSamplesEachStepByTheirOwnTimes) {
  for (const unsigned idle : {0u, 4u}) {
    SCOPED_TRACE(idle);
    StepPlan plan(100.0, idle);
    struct Event {
      double at_s;
      int sample;  // -1: the loop's tick
    };
    std::vector<Event> events;
    for (int k = 0; k < 100; ++k) {
      events.push_back({k * kPeriodS + (k % 2 == 1 ? 0.008 : 0.0005), k});
      events.push_back({k * kPeriodS + 0.0095, -1});  // after both kinds of arrival
    }
    std::sort(events.begin(), events.end(),
              [](const Event& a, const Event& b) { return a.at_s < b.at_s; });
    int encoder_steps = 0;
    int tick_steps = 0;
    unsigned skip = 0;
    for (const Event& e : events) {
      if (e.sample >= 0) {
        encoder_steps += plan.on_encoders(e.at_s, e.sample * kPeriodS).run;
      } else if (skip > 0) {
        --skip;
      } else {
        tick_steps += plan.on_tick(e.at_s).run;
        skip = plan.idle_ticks();
      }
    }
    EXPECT_EQ(encoder_steps, 100);
    EXPECT_EQ(tick_steps, 0);
  }
}

// Encoders slower than the loop (half its rate) do not cover it: every tick runs, and the robot
// still steps at the loop's rate.
TEST(StepPlan, SlowEncodersLeaveNoTickOut) {
  StepPlan plan(100.0, 4);
  int steps = 0;
  for (int k = 0; k < 100; ++k) {
    if (k % 2 == 0) {
      steps += plan.on_encoders(k * kPeriodS + 0.001, k * kPeriodS + 0.001).run;
    }
    steps += plan.on_tick(k * kPeriodS + 0.005).run;
    EXPECT_EQ(plan.idle_ticks(), 0u) << k;
  }
  EXPECT_EQ(steps, 100);
}

// Without idle ticks (the default), no tick is ever left out.
TEST(StepPlan, NoIdleTicksByDefault) {
  StepPlan plan(100.0);
  for (int k = 0; k < 20; ++k) {
    plan.on_encoders(k * kPeriodS + 0.0004, k * kPeriodS + 0.0004);
    plan.on_tick(k * kPeriodS + 0.0063);
    EXPECT_EQ(plan.idle_ticks(), 0u);
  }
}

TEST(StepPlan, RefusesABadLoopRate) {
  EXPECT_THROW(StepPlan(0.0), std::invalid_argument);
  EXPECT_THROW(StepPlan(-5.0), std::invalid_argument);
  EXPECT_THROW(StepPlan(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace coop::ugv
