// StepPlan: in real time a UGV agent's full step follows its encoder samples, the loop's tick
// only fills in for missing ones, and a cycle writes one wheel command unless a velocity command
// arrives.
#include "step_plan.hpp"

#include <cmath>
#include <stdexcept>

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
    const auto e = plan.on_encoders(k * kPeriodS + 0.0004);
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
  EXPECT_TRUE(plan.on_encoders(0.006).run);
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
      steps += plan.on_encoders(k * kPeriodS + 0.001).run;
    }
    steps += plan.on_tick(k * kPeriodS + 0.005).run;
  }
  EXPECT_EQ(steps, 100);  // still one full step per loop period
}

TEST(StepPlan, EncodersFasterThanTheLoopStepAtMostEveryHalfPeriod) {
  StepPlan plan(100.0);
  int steps = 0;
  for (int k = 0; k < 400; ++k) {  // 400 Hz encoders for 1 s
    steps += plan.on_encoders(k * 0.0025).run;
  }
  EXPECT_EQ(steps, 200);
}

TEST(StepPlan, ACommandStepTakesTheNextFullStepsWheelCommand) {
  StepPlan plan(100.0);
  EXPECT_TRUE(plan.on_encoders(0.000).wheels);
  plan.on_command_step();  // wrote the wheels at 0.004
  const auto e = plan.on_encoders(0.010);
  EXPECT_TRUE(e.run);      // odometry, v_oa and the state still go out
  EXPECT_FALSE(e.wheels);  // the command step's wheels are 6 ms old
  EXPECT_TRUE(plan.on_encoders(0.020).wheels);
  // the same when the tick runs the full step
  plan.on_command_step();
  const auto t = plan.on_tick(0.025);  // an encoder step ran since the last tick: no step
  EXPECT_FALSE(t.run);
  const auto t2 = plan.on_tick(0.035);
  EXPECT_TRUE(t2.run);
  EXPECT_FALSE(t2.wheels);
  EXPECT_TRUE(plan.on_tick(0.045).wheels);
}

TEST(StepPlan, RefusesABadLoopRate) {
  EXPECT_THROW(StepPlan(0.0), std::invalid_argument);
  EXPECT_THROW(StepPlan(-5.0), std::invalid_argument);
  EXPECT_THROW(StepPlan(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace coop::ugv
