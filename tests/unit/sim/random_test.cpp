// Reproducible random streams.
#include "coop/sim/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

namespace coop::sim {
namespace {

TEST(RandomStream, EngineIsTheStandardMt19937_64) {
  RandomStream stream(5489);  // the default seed of std::mt19937_64
  std::uint64_t value = 0;
  for (int i = 0; i < 10000; ++i) {
    value = stream.raw();
  }
  EXPECT_EQ(value, 9981545732273789042ULL);  // [rand.predef] in the C++ standard
}

TEST(RandomStream, NormalSequenceIsFixedForASeed) {
  RandomStream stream(42);
  // Golden values of our Box-Muller transform over the standard engine.
  const double expected[] = {-1.0771745442782885, -1.2860634502166481, 1.0945198485006107,
                             1.2616856516484893};
  for (double value : expected) {
    EXPECT_DOUBLE_EQ(stream.normal(), value);
  }
}

TEST(RandomStream, NormalHasZeroMeanAndUnitVariance) {
  RandomStream stream(3);
  const int n = 200000;
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = stream.normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.01);
}

TEST(RandomStream, UniformStaysInTheUnitInterval) {
  RandomStream stream(4);
  for (int i = 0; i < 100000; ++i) {
    const double u = stream.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LT(stream.below(7), 7U);
  }
}

TEST(RandomStream, PoissonHasTheRequestedMean) {
  RandomStream stream(5);
  const int n = 100000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += stream.poisson(2.5, 100);
  }
  EXPECT_NEAR(sum / n, 2.5, 0.03);
}

TEST(RandomStream, DerivedSeedsDifferPerStreamAndRobot) {
  EXPECT_NE(derive_seed(1, StreamKind::kImu), derive_seed(1, StreamKind::kCamera));
  EXPECT_NE(derive_seed(1, StreamKind::kLaser, 1), derive_seed(1, StreamKind::kLaser, 2));
  EXPECT_NE(derive_seed(1, StreamKind::kLaser, 1), derive_seed(2, StreamKind::kLaser, 1));
  EXPECT_EQ(derive_seed(9, StreamKind::kWind), derive_seed(9, StreamKind::kWind));
}

}  // namespace
}  // namespace coop::sim
