#include "coop/runtime/rate_loop.hpp"

#include <limits>
#include <thread>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

using namespace std::chrono_literals;

TEST(RateLoop, RejectsInvalidRates) {
  EXPECT_THROW(RateLoop(0.0), std::invalid_argument);
  EXPECT_THROW(RateLoop(-5.0), std::invalid_argument);
  EXPECT_THROW(RateLoop(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(RateLoop(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(RateLoop, PeriodMatchesRate) { EXPECT_NEAR(RateLoop(250.0).period_s(), 0.004, 1e-9); }

TEST(RateLoop, SlowIterationsAreCountedAsOverruns) {
  RateLoop loop(1000.0);
  StopFlag stop;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(loop.wait_next(stop));
    std::this_thread::sleep_for(3ms);  // three periods of work
  }
  EXPECT_EQ(loop.iterations(), 5u);
  EXPECT_GE(loop.overruns(), 4u);
}

TEST(RateLoop, FastIterationsDoNotOverrun) {
  RateLoop loop(50.0);
  StopFlag stop;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(loop.wait_next(stop));
  }
  EXPECT_EQ(loop.overruns(), 0u);
}

TEST(RateLoop, RejectsInvalidCatchUp) {
  EXPECT_THROW(RateLoop(100.0, -0.1), std::invalid_argument);
  EXPECT_THROW(RateLoop(100.0, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(RateLoop(100.0, 61.0), std::invalid_argument);
}

// One iteration stalls for ten periods; the loop may catch up 0.2 s, so the nine late ticks run
// at once and the tenth iteration starts right after the stall (without catching up it would
// start 80 ms after it).
TEST(RateLoop, ALagWithinTheCatchUpKeepsTheSchedule) {
  RateLoop loop(100.0, 0.2);
  StopFlag stop;
  ASSERT_TRUE(loop.wait_next(stop));
  const auto first = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(100ms);
  for (int i = 1; i < 10; ++i) {
    ASSERT_TRUE(loop.wait_next(stop));
  }
  const auto elapsed = std::chrono::steady_clock::now() - first;
  EXPECT_GE(elapsed, 99ms);
  EXPECT_LT(elapsed, 170ms) << "without catching up it would take 180 ms";
  EXPECT_EQ(loop.overruns(), 0u);
  EXPECT_EQ(loop.caught_up(), 9u);
}

TEST(RateLoop, ALagBeyondTheCatchUpRestartsTheSchedule) {
  RateLoop loop(100.0, 0.02);
  StopFlag stop;
  ASSERT_TRUE(loop.wait_next(stop));
  std::this_thread::sleep_for(60ms);
  ASSERT_TRUE(loop.wait_next(stop));
  EXPECT_EQ(loop.overruns(), 1u);
  EXPECT_EQ(loop.caught_up(), 0u);
}

// skip(4) at 100 Hz: the next iteration is the fifth tick after, on the same schedule, and the
// skipped ticks count in the measured rate.
TEST(RateLoop, SkippedTicksAreLeftOutOnTheSameSchedule) {
  RateLoop loop(100.0);
  StopFlag stop;
  ASSERT_TRUE(loop.wait_next(stop));
  const auto first = std::chrono::steady_clock::now();
  loop.skip(4);
  ASSERT_TRUE(loop.wait_next(stop));
  EXPECT_GE(std::chrono::steady_clock::now() - first, 49ms) << "tick 5, 50 ms after tick 0";
  ASSERT_TRUE(loop.wait_next(stop));  // tick 6
  const auto elapsed = std::chrono::steady_clock::now() - first;
  EXPECT_GE(elapsed, 59ms);
  EXPECT_EQ(loop.iterations(), 3u);
  EXPECT_EQ(loop.skipped(), 4u);
  EXPECT_EQ(loop.overruns(), 0u);
  // 7 ticks of the schedule in about 60 ms: about 100 Hz, not the 3 iterations' 33 Hz.
  EXPECT_GT(loop.measured_rate_hz(), 60.0);
}

TEST(RateLoop, StopInterruptsTheSleepAtOnce) {
  RateLoop loop(0.1);  // one tick every 10 s
  StopFlag stop;
  ASSERT_TRUE(loop.wait_next(stop));  // first tick is immediate
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    stop.request();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(loop.wait_next(stop));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  stopper.join();
}

}  // namespace
}  // namespace coop::runtime
