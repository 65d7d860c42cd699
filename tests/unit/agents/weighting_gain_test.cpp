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

TEST(WeightingGain, BadInputRejected) {
  WeightingGainBroadcaster b(200.0, 0.5);
  EXPECT_FALSE(b.on_oa(1, 1.0, {std::nan(""), 0.0}));
  EXPECT_FALSE(b.on_oa(1, 1.0, {100.0, 0.0}));
  EXPECT_FALSE(b.set_k_oa(-1.0));
  EXPECT_EQ(b.rejected(), 3u);
  EXPECT_DOUBLE_EQ(b.k_oa_s_m(), 200.0);
  EXPECT_THROW(WeightingGainBroadcaster(-1.0, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace coop::weighting
