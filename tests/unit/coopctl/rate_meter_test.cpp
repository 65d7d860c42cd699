// RateMeter: the figures behind `coopctl topic hz`.
#include <gtest/gtest.h>

#include "topic_tools.hpp"

namespace coop::coopctl {
namespace {

constexpr std::int64_t kMs = 1000000;

TEST(RateMeter, RateAndGapsOfARegularStream) {
  RateMeter m;
  for (int i = 0; i < 101; ++i) {
    m.add(i * 10 * kMs, static_cast<std::uint64_t>(i + 1));
  }
  const auto f = m.window();
  EXPECT_EQ(f.samples, 100u);
  EXPECT_NEAR(f.rate_hz, 100.0, 1e-9);
  EXPECT_NEAR(f.min_gap_s, 0.01, 1e-12);
  EXPECT_NEAR(f.max_gap_s, 0.01, 1e-12);
  EXPECT_NEAR(f.std_gap_s, 0.0, 1e-9);
  EXPECT_EQ(f.seq_gaps, 0u);
  EXPECT_EQ(m.total(), 101u);
}

TEST(RateMeter, SequenceGapsCountMissingSamplesAndARestartIsNotALoss) {
  RateMeter m;
  std::int64_t t = 0;
  for (std::uint64_t seq : {1, 2, 3, 7, 8, 1, 2, 4}) {
    m.add(t += 10 * kMs, seq);
  }
  // 4, 5, 6 missing; the writer restarted at 1 (no gap); 3 missing after the restart.
  EXPECT_EQ(m.window().seq_gaps, 4u);
}

TEST(RateMeter, WindowsStartAfresh) {
  RateMeter m;
  m.add(0, 0);
  m.add(10 * kMs, 0);
  m.add(30 * kMs, 0);
  auto f = m.window();
  EXPECT_EQ(f.samples, 2u);
  EXPECT_NEAR(f.max_gap_s, 0.02, 1e-12);
  EXPECT_NEAR(f.rate_hz, 1.0 / 0.015, 1e-9);
  m.add(35 * kMs, 0);
  f = m.window();
  EXPECT_EQ(f.samples, 1u) << "the gap to the last sample of the previous window counts";
  EXPECT_NEAR(f.max_gap_s, 0.005, 1e-12);
  f = m.window();
  EXPECT_EQ(f.samples, 0u);
  EXPECT_EQ(f.rate_hz, 0.0);
}

}  // namespace
}  // namespace coop::coopctl
