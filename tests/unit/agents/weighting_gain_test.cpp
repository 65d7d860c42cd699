#include "weighting_gain.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace coop::weighting {
namespace {

TEST(WeightingGain, OneWithoutAvoidance) {
  WeightingGainBroadcaster b(200.0, 0.5);
  EXPECT_DOUBLE_EQ(b.gain(0.0).w_g, 1.0);
  b.on_oa(1, 0.0, Eigen::Vector2d::Zero());
  EXPECT_DOUBLE_EQ(b.gain(0.0).w_g, 1.0);
  EXPECT_EQ(b.gain(0.0).contributors, 1u);
}

TEST(WeightingGain, UsesTheLargestNorm) {
  WeightingGainBroadcaster b(200.0, 0.5);
  b.on_oa(1, 1.0, {0.03, 0.04});  // 0.05
  b.on_oa(2, 1.0, {0.1, 0.0});
  const GainResult g = b.gain(1.0);
  EXPECT_DOUBLE_EQ(g.max_v_oa_m_s, 0.1);
  EXPECT_DOUBLE_EQ(g.w_g, 1.0 + 200.0 * 0.1);
}

TEST(WeightingGain, StaleTermsAreLeftOut) {
  WeightingGainBroadcaster b(200.0, 0.5);
  b.on_oa(1, 1.0, {0.1, 0.0});
  EXPECT_DOUBLE_EQ(b.gain(1.6).w_g, 1.0);
  EXPECT_EQ(b.gain(1.6).contributors, 0u);
}

// Lockstep: a UGV's v_oa of the current tick may or may not have arrived when the gain is
// computed; the gain uses the previous tick's term, so the outcome does not depend on it.
TEST(WeightingGain, LockstepGainUsesEachRobotsTermOfAnEarlierTick) {
  for (const bool lockstep : {false, true}) {
    WeightingGainBroadcaster b(200.0, 0.5);
    b.set_only_earlier_terms(lockstep);
    ASSERT_TRUE(b.on_oa(1, 0.99, {0.01, 0.0}));
    ASSERT_TRUE(b.on_oa(1, 1.0, {0.05, 0.0}));   // this tick's, already here
    ASSERT_TRUE(b.on_oa(1, 0.98, {0.09, 0.0}));  // late: changes nothing
    ASSERT_TRUE(b.on_oa(2, 1.0, {0.02, 0.0}));   // robot 2 has no earlier term yet
    const GainResult g = b.gain(1.0);
    EXPECT_DOUBLE_EQ(g.max_v_oa_m_s, lockstep ? 0.01 : 0.05) << "lockstep " << lockstep;
    EXPECT_EQ(g.contributors, lockstep ? 1u : 2u);
    EXPECT_DOUBLE_EQ(b.gain(1.01).max_v_oa_m_s, 0.05) << "next tick: 1.0 is an earlier tick";
  }
}

TEST(WeightingGain, BadInputRejected) {
  WeightingGainBroadcaster b(200.0, 0.5);
  EXPECT_FALSE(b.on_oa(1, 1.0, {std::nan(""), 0.0}));
  EXPECT_FALSE(b.on_oa(1, 1.0, {100.0, 0.0}));
  EXPECT_FALSE(b.set_k_oa(-1.0));
  EXPECT_EQ(b.rejected(), 3u);
  EXPECT_DOUBLE_EQ(b.k_oa_s_m(), 200.0);
  EXPECT_THROW(WeightingGainBroadcaster(-1.0, 0.5), std::invalid_argument);
}

TEST(WeightingGain, TermsOfRobotsOutsideTheTeamAreRefused) {
  WeightingGainBroadcaster b(200.0, 0.5, {1, 2});
  EXPECT_FALSE(b.on_oa(99, 1.0, {0.5, 0.0}));
  EXPECT_EQ(b.unknown_ids().count(99), 1u);
  EXPECT_DOUBLE_EQ(b.gain(1.0).w_g, 1.0) << "never applied";
  EXPECT_TRUE(b.on_oa(2, 1.0, {0.1, 0.0}));
  EXPECT_EQ(b.rejected(), 1u);
}

TEST(WeightingGain, FutureStampedTermsAndAbsurdSlopesAreRefused) {
  WeightingGainBroadcaster b(200.0, 0.5);
  b.gain(1.0);
  EXPECT_FALSE(b.on_oa(1, 1e6, {0.5, 0.0}));
  EXPECT_DOUBLE_EQ(b.gain(1.0).w_g, 1.0);
  EXPECT_FALSE(b.set_k_oa(1e300));
  EXPECT_DOUBLE_EQ(b.k_oa_s_m(), 200.0);
  EXPECT_THROW(WeightingGainBroadcaster(1e5, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace coop::weighting
