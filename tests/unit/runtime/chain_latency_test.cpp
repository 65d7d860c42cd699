#include "coop/runtime/chain_latency.hpp"

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

constexpr std::int64_t kUs = 1000;

TEST(ChainLatency, OnlyTheFirstSampleOfEachOriginCountsPerRobot) {
  ChainLatency c;
  EXPECT_TRUE(c.add(1, 10, 0, 300 * kUs));
  EXPECT_FALSE(c.add(1, 10, 0, 10300 * kUs));  // re-sent 10 ms later on the same frame
  EXPECT_TRUE(c.add(2, 10, 0, 400 * kUs));     // the same frame, another robot
  EXPECT_TRUE(c.add(1, 11, 1000 * kUs, 1500 * kUs));
  EXPECT_EQ(c.count(), 3U);
  const LatencySummary s = c.total();
  EXPECT_EQ(s.count, 3U);
  EXPECT_DOUBLE_EQ(s.p50_us, 400.0);
  EXPECT_DOUBLE_EQ(s.max_us, 500.0);
}

TEST(ChainLatency, ImplausibleStampsAreNotCounted) {
  ChainLatency c;
  EXPECT_FALSE(c.add(1, 1, 5000 * kUs, 1000 * kUs));  // received before it was sent
  EXPECT_FALSE(c.add(1, 2, 0, 61'000'000 * kUs));     // a minute late: not a stamp of this run
  EXPECT_EQ(c.count(), 0U);
  EXPECT_EQ(c.total().count, 0U);
}

TEST(ChainLatency, WindowsAreSeparateAndTheRunIsKeptWhole) {
  ChainLatency c;
  for (std::uint64_t k = 1; k <= 10; ++k) c.add(1, k, 0, static_cast<std::int64_t>(k) * 100 * kUs);
  const LatencySummary first = c.take_window();
  EXPECT_EQ(first.count, 10U);
  EXPECT_EQ(c.take_window().count, 0U);
  c.add(1, 11, 0, 5000 * kUs);
  const LatencySummary second = c.take_window();
  EXPECT_EQ(second.count, 1U);
  EXPECT_DOUBLE_EQ(second.p50_us, 5000.0);
  EXPECT_EQ(c.total().count, 11U);
}

TEST(ChainLatency, ABoundedSampleStillGivesTheRunsPercentiles) {
  ChainLatency c(1000);
  // 100000 latencies uniform over 0..999 us: the retained 1000 keep the median near 500.
  for (std::uint64_t k = 1; k <= 100000; ++k) {
    c.add(1, k, 0, static_cast<std::int64_t>(k % 1000) * kUs);
  }
  EXPECT_EQ(c.count(), 100000U);
  const LatencySummary s = c.total();
  EXPECT_EQ(s.count, 1000U);
  EXPECT_NEAR(s.p50_us, 500.0, 60.0);
  EXPECT_NEAR(s.p90_us, 900.0, 40.0);
}

}  // namespace
}  // namespace coop::runtime
