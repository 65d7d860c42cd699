#include "coop/runtime/stream_stats.hpp"

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

TEST(StreamStats, CountsGapsAsLosses) {
  StreamStats s;
  for (std::uint64_t seq : {1, 2, 3, 6, 7, 10}) {
    s.add(seq, 0, 1000);
  }
  EXPECT_EQ(s.received(), 6u);
  EXPECT_EQ(s.lost(), 4u);  // 4, 5, 8, 9
  EXPECT_EQ(s.last_seq(), 10u);
}

TEST(StreamStats, LateSampleFillsItsGap) {
  StreamStats s;
  s.add(1, 0, 0);
  s.add(3, 0, 0);
  EXPECT_EQ(s.lost(), 1u);
  s.add(2, 0, 0);
  EXPECT_EQ(s.lost(), 0u);
  EXPECT_EQ(s.out_of_order(), 1u);
}

TEST(StreamStats, StreamJoinedMidwayIsNotALoss) {
  StreamStats s;
  s.add(500, 0, 0);
  s.add(501, 0, 0);
  EXPECT_EQ(s.lost(), 0u);
}

TEST(StreamStats, PercentilesOfKnownLatencies) {
  StreamStats s;
  for (int i = 1; i <= 101; ++i) {
    s.add(static_cast<std::uint64_t>(i), 0, i * 1000);  // 1..101 us
  }
  const LatencySummary l = s.window_latency();
  EXPECT_EQ(l.count, 101u);
  EXPECT_DOUBLE_EQ(l.p50_us, 51.0);
  EXPECT_DOUBLE_EQ(l.p90_us, 91.0);
  EXPECT_DOUBLE_EQ(l.p99_us, 100.0);
  EXPECT_DOUBLE_EQ(l.max_us, 101.0);
  EXPECT_DOUBLE_EQ(l.mean_us, 51.0);
  EXPECT_GT(l.jitter_us, 29.0);
  EXPECT_LT(l.jitter_us, 30.0);
}

TEST(StreamStats, WindowResetsButTotalKeeps) {
  StreamStats s;
  s.add(1, 0, 5000);
  s.reset_window();
  s.add(2, 0, 1000);
  EXPECT_EQ(s.window_latency().count, 1u);
  EXPECT_DOUBLE_EQ(s.window_latency().max_us, 1.0);
  EXPECT_EQ(s.total_latency().count, 2u);
  EXPECT_DOUBLE_EQ(s.total_latency().max_us, 5.0);
}

TEST(StreamStats, EmptyIsZero) {
  StreamStats s;
  EXPECT_EQ(s.lost(), 0u);
  EXPECT_EQ(s.window_latency().count, 0u);
}

}  // namespace
}  // namespace coop::runtime
