#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "coop/runtime/logging.hpp"

namespace coop::runtime {
namespace {

using namespace std::chrono_literals;

TEST(RepeatLimiter, RepeatsWithinTheIntervalAreCountedAndReportedWithTheNextOneLetThrough) {
  RepeatLimiter limiter(10s);
  const auto t0 = RepeatLimiter::Clock::time_point{} + 100s;
  std::uint64_t left_out = 99;
  ASSERT_TRUE(limiter.admit("port stuck", t0, &left_out));
  EXPECT_EQ(left_out, 0U) << "the first of a kind passes";
  for (int i = 1; i <= 1000; ++i) {
    EXPECT_FALSE(limiter.admit("port stuck", t0 + i * 1ms, &left_out)) << i;
  }
  EXPECT_TRUE(limiter.admit("another message", t0 + 2s, &left_out)) << "texts are separate";
  EXPECT_EQ(left_out, 0U);
  EXPECT_FALSE(limiter.admit("port stuck", t0 + 9999ms, &left_out));
  ASSERT_TRUE(limiter.admit("port stuck", t0 + 10s, &left_out)) << "the interval has passed";
  EXPECT_EQ(left_out, 1001U) << "every one held back since the last let through";
  EXPECT_FALSE(limiter.admit("port stuck", t0 + 11s, &left_out)) << "a new interval begins";
  ASSERT_TRUE(limiter.admit("port stuck", t0 + 25s, &left_out));
  EXPECT_EQ(left_out, 1U);
}

TEST(RepeatLimiter, RemembersAtMostMaxKindsForgettingTheOldestFirst) {
  RepeatLimiter limiter(10s, 2);
  const auto t0 = RepeatLimiter::Clock::time_point{} + 100s;
  std::uint64_t left_out = 0;
  ASSERT_TRUE(limiter.admit("a", t0, &left_out));
  ASSERT_TRUE(limiter.admit("b", t0 + 1s, &left_out));
  ASSERT_TRUE(limiter.admit("c", t0 + 2s, &left_out)) << "a third kind forgets 'a'";
  EXPECT_TRUE(limiter.admit("a", t0 + 3s, &left_out)) << "'a' is new again";
  EXPECT_EQ(left_out, 0U);
  EXPECT_FALSE(limiter.admit("c", t0 + 4s, &left_out)) << "'c' is still remembered";
}

}  // namespace
}  // namespace coop::runtime
