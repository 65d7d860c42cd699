#include "coop/runtime/decimator.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

int due_count(Decimator& d, double from_s, double to_s, double step_s) {
  int n = 0;
  for (int k = 0; from_s + k * step_s < to_s - 1e-12; ++k) {
    n += d.due(from_s + k * step_s) ? 1 : 0;
  }
  return n;
}

TEST(Decimator, ZeroRateMakesEveryStepDue) {
  Decimator d(0.0);
  EXPECT_EQ(due_count(d, 0.0, 1.0, 0.01), 100);
}

TEST(Decimator, HalvesAHundredHertzLoopAtFiftyHertz) {
  Decimator d(50.0);
  EXPECT_TRUE(d.due(0.0));
  EXPECT_FALSE(d.due(0.01));
  EXPECT_TRUE(d.due(0.02));
  EXPECT_FALSE(d.due(0.03));
  // Sim times accumulated in floating point land a hair before the period: still due.
  double t = 0.0;
  for (int i = 0; i < 4; ++i) t += 0.01;
  EXPECT_TRUE(d.due(t));
}

TEST(Decimator, KeepsTheRateOverALongRunWithoutDrift) {
  Decimator d(30.0);
  double t = 0.0;
  int n = 0;
  for (int k = 0; k < 10000; ++k) {  // 100 s of a 100 Hz loop, times summed as a loop does
    n += d.due(t) ? 1 : 0;
    t += 0.01;
  }
  EXPECT_NEAR(n, 3000, 2);
}

TEST(Decimator, AGapRestartsThePhaseInsteadOfABurst) {
  Decimator d(50.0);
  EXPECT_TRUE(d.due(0.0));
  EXPECT_TRUE(d.due(1.0)) << "first step after a 1 s stall";
  EXPECT_FALSE(d.due(1.01)) << "no catching up on the 49 periods missed";
  EXPECT_TRUE(d.due(1.02));
}

TEST(Decimator, ARateAboveTheLoopsIsEveryStep) {
  Decimator d(1000.0);
  EXPECT_EQ(due_count(d, 0.0, 1.0, 0.01), 100);
}

TEST(Decimator, RefusesNegativeAndNonFiniteRates) {
  EXPECT_THROW(Decimator(-1.0), std::invalid_argument);
  EXPECT_THROW(Decimator(std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace coop::runtime
