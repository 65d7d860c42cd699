// Differential-drive kinematics: closed-form arc, limits, feature point, ideal integrator.
#include "coop/sim/ugv.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "coop/sim/geometry.hpp"

namespace coop::sim {
namespace {

constexpr double kDt = 1e-3;

TEST(Unicycle, MatchesTheClosedFormArcForConstantWheelSpeeds) {
  const UgvParams params;
  UgvState state;
  state.axle_position_m = Eigen::Vector2d(0.3, -0.1);
  state.heading_rad = 0.4;
  state.left_wheel_rad_s = 10.0;
  state.right_wheel_rad_s = 14.0;
  const double v = params.wheel_radius_m * (14.0 + 10.0) / 2.0;
  const double w = params.wheel_radius_m * (14.0 - 10.0) / params.axle_length_m;
  double worst_m = 0.0;
  for (int k = 1; k <= 10000; ++k) {
    step_unicycle(params, state, 10.0, 14.0, kDt);
    const double t = k * kDt;
    const Eigen::Vector2d expected(0.3 + v / w * (std::sin(0.4 + w * t) - std::sin(0.4)),
                                   -0.1 - v / w * (std::cos(0.4 + w * t) - std::cos(0.4)));
    worst_m = std::max(worst_m, (state.axle_position_m - expected).norm());
  }
  std::printf("[ integrator ] unicycle arc, 10 s at 1 kHz: max position error %.3e m\n", worst_m);
  EXPECT_LT(worst_m, 1e-12);
  EXPECT_NEAR(state.heading_rad, wrap_angle_rad(0.4 + w * 10.0), 1e-12);
  EXPECT_NEAR(state.left_angle_rad, 100.0, 1e-9);
  EXPECT_NEAR(state.right_angle_rad, 140.0, 1e-9);
}

TEST(Unicycle, DrivesStraightWithEqualWheelSpeeds) {
  const UgvParams params;
  UgvState state;
  state.heading_rad = -0.7;
  state.left_wheel_rad_s = state.right_wheel_rad_s = 20.0;
  for (int k = 0; k < 1000; ++k) {
    step_unicycle(params, state, 20.0, 20.0, kDt);
  }
  const double d = 20.0 * params.wheel_radius_m;
  EXPECT_NEAR(state.axle_position_m.x(), d * std::cos(-0.7), 1e-12);
  EXPECT_NEAR(state.axle_position_m.y(), d * std::sin(-0.7), 1e-12);
  EXPECT_EQ(state.heading_rad, -0.7);
}

TEST(Unicycle, WheelSpeedIsClampedToItsLimit) {
  const UgvParams params;
  UgvState state;
  for (int k = 0; k < 2000; ++k) {
    step_unicycle(params, state, 1000.0, -1000.0, kDt);
  }
  EXPECT_EQ(state.left_wheel_rad_s, params.max_wheel_speed_rad_s);
  EXPECT_EQ(state.right_wheel_rad_s, -params.max_wheel_speed_rad_s);
  EXPECT_NEAR(params.max_wheel_speed_rad_s * params.wheel_radius_m, 0.5, 1e-12);
}

TEST(Unicycle, WheelAccelerationIsLimited) {
  const UgvParams params;
  UgvState state;
  for (int k = 1; k <= 100; ++k) {
    step_unicycle(params, state, params.max_wheel_speed_rad_s, 0.0, kDt);
    ASSERT_NEAR(state.left_wheel_rad_s, k * kDt * params.max_wheel_accel_rad_s2, 1e-9);
  }
}

TEST(Unicycle, FeaturePointIsAheadOfTheAxle) {
  const UgvParams params;
  UgvState state;
  state.axle_position_m = Eigen::Vector2d(1.0, 2.0);
  state.heading_rad = 3.14159265358979 / 2.0;
  const Eigen::Vector2d feature = feature_point_m(params, state);
  EXPECT_NEAR(feature.x(), 1.0, 1e-12);
  EXPECT_NEAR(feature.y(), 2.0 + params.feature_offset_m, 1e-12);
  EXPECT_LT(
      (axle_from_feature_m(params, feature, state.heading_rad) - state.axle_position_m).norm(),
      1e-15);
}

TEST(IdealUgv, FeaturePointIsASingleIntegrator) {
  const UgvParams params;
  UgvState state;
  state.heading_rad = 2.5;
  Eigen::Vector2d expected = feature_point_m(params, state);
  for (int k = 0; k < 5000; ++k) {
    const double t = k * kDt;
    const Eigen::Vector2d u(0.2 * std::cos(t), 0.1 + 0.05 * std::sin(3.0 * t));
    step_feature_integrator(params, state, u, kDt);
    expected += u * kDt;
  }
  EXPECT_LT((feature_point_m(params, state) - expected).norm(), 1e-12);
}

TEST(IdealUgv, HeadingTurnsTowardTheCommandedVelocity) {
  const UgvParams params;
  UgvState state;
  state.heading_rad = -2.0;
  for (int k = 0; k < 5000; ++k) {
    step_feature_integrator(params, state, Eigen::Vector2d(0.0, 0.2), kDt);
  }
  EXPECT_NEAR(state.heading_rad, 3.14159265358979 / 2.0, 1e-6);
  // Wheel speeds realize the motion: forward speed 0.2 m/s once aligned, no turning.
  EXPECT_NEAR(state.left_wheel_rad_s * params.wheel_radius_m, 0.2, 1e-6);
  EXPECT_NEAR(state.right_wheel_rad_s * params.wheel_radius_m, 0.2, 1e-6);
}

TEST(Geometry, TimeOfImpactOfAMovingDisc) {
  EXPECT_DOUBLE_EQ(time_of_impact({-1.0, 0.0}, {2.0, 0.0}, {0.0, 0.0}, 0.5), 0.25);
  EXPECT_GT(time_of_impact({-1.0, 0.0}, {0.2, 0.0}, {0.0, 0.0}, 0.5), 1.0);   // too short
  EXPECT_GT(time_of_impact({-1.0, 0.0}, {-2.0, 0.0}, {0.0, 0.0}, 0.5), 1.0);  // moving away
  EXPECT_GT(time_of_impact({-1.0, 1.0}, {2.0, 0.0}, {0.0, 0.0}, 0.5), 1.0);   // passes by
  EXPECT_EQ(time_of_impact({-0.5, 0.0}, {1.0, 0.0}, {0.0, 0.0}, 0.5), 0.0);   // touching, inward
}

TEST(Geometry, RayCircleRange) {
  const Circle circle{{2.0, 0.0}, 0.5};
  EXPECT_DOUBLE_EQ(ray_circle_range_m({0.0, 0.0}, {1.0, 0.0}, circle), 1.5);
  EXPECT_TRUE(std::isinf(ray_circle_range_m({0.0, 0.0}, {-1.0, 0.0}, circle)));
  EXPECT_TRUE(std::isinf(ray_circle_range_m({0.0, 0.0}, {0.0, 1.0}, circle)));
}

}  // namespace
}  // namespace coop::sim
