// Invalid inputs are refused and counted, never applied; what the localizer reports before it
// has the UAV state.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "localizer.hpp"

namespace coop::localizer {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

LocalizerConfig team() {
  LocalizerConfig c;
  c.ugv_ids = {3, 7};
  return c;
}

/// Level hover at 3 m: UAV body axes = world axes, camera looking down.
void hover(Localizer& loc, double t) {
  ASSERT_EQ(loc.on_attitude({t, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()}),
            InputResult::kAccepted);
  ASSERT_EQ(loc.on_altitude({t, 3.0}), InputResult::kAccepted);
  ASSERT_EQ(loc.on_velocity({t, Eigen::Vector3d::Zero()}), InputResult::kAccepted);
}

CameraFrame frame(double t, std::vector<Eigen::Vector2d> points = {}) {
  CameraFrame f;
  f.time_s = t;
  f.points_px = std::move(points);
  return f;
}

OdometrySample odometry(std::uint32_t id, double t) {
  OdometrySample o;
  o.robot_id = id;
  o.time_s = t;
  return o;
}

TEST(LocalizerInput, OdometryWithNaNIsRefusedAndCounted) {
  Localizer loc(team());
  OdometrySample o = odometry(3, 1.0);
  o.heading_rad = kNaN;
  EXPECT_EQ(loc.on_odometry(o), InputResult::kNonFinite);
  o = odometry(3, 1.0);
  o.linear_m_s = kInf;
  EXPECT_EQ(loc.on_odometry(o), InputResult::kNonFinite);
  EXPECT_EQ(loc.counters().odometry.non_finite, 2u);
  EXPECT_EQ(loc.counters().rejected(), 2u);
}

TEST(LocalizerInput, OdometryOfAnUnknownRobotIsRefused) {
  Localizer loc(team());
  EXPECT_EQ(loc.on_odometry(odometry(4, 1.0)), InputResult::kUnknownId);
  EXPECT_EQ(loc.counters().odometry.unknown_id, 1u);
  EXPECT_EQ(loc.on_odometry(odometry(7, 1.0)), InputResult::kAccepted);
}

TEST(LocalizerInput, AbsurdOdometryIsRefused) {
  Localizer loc(team());
  OdometrySample o = odometry(3, 1.0);
  o.x_m = 1e9;
  EXPECT_EQ(loc.on_odometry(o), InputResult::kOutOfRange);
  o = odometry(3, -1.0);
  EXPECT_EQ(loc.on_odometry(o), InputResult::kOutOfRange);
  o = odometry(3, 1.0);
  o.angular_rad_s = 1e4;
  EXPECT_EQ(loc.on_odometry(o), InputResult::kOutOfRange);
  EXPECT_EQ(loc.counters().odometry.out_of_range, 3u);
}

TEST(LocalizerInput, SamplesNotNewerThanThePreviousAreRefused) {
  Localizer loc(team());
  EXPECT_EQ(loc.on_odometry(odometry(3, 2.0)), InputResult::kAccepted);
  EXPECT_EQ(loc.on_odometry(odometry(3, 2.0)), InputResult::kOutOfOrder);
  EXPECT_EQ(loc.on_odometry(odometry(3, 1.0)), InputResult::kOutOfOrder);
  EXPECT_EQ(loc.on_odometry(odometry(7, 1.0)), InputResult::kAccepted) << "per robot";
  EXPECT_EQ(loc.on_altitude({1.0, 2.0}), InputResult::kAccepted);
  EXPECT_EQ(loc.on_altitude({0.5, 2.0}), InputResult::kOutOfOrder);
  EXPECT_EQ(loc.counters().odometry.out_of_order, 2u);
  EXPECT_EQ(loc.counters().altitude.out_of_order, 1u);
}

TEST(LocalizerInput, NonUnitQuaternionIsRefused) {
  Localizer loc(team());
  AttitudeSample a{1.0, Eigen::Quaterniond(1.0, 0.1, 0.0, 0.0), Eigen::Vector3d::Zero()};
  EXPECT_EQ(loc.on_attitude(a), InputResult::kOutOfRange);
  a.attitude = Eigen::Quaterniond(kNaN, 0.0, 0.0, 0.0);
  EXPECT_EQ(loc.on_attitude(a), InputResult::kNonFinite);
  a.attitude = Eigen::Quaterniond::Identity();
  a.angular_velocity_rad_s = Eigen::Vector3d(0.0, 1e3, 0.0);
  EXPECT_EQ(loc.on_attitude(a), InputResult::kOutOfRange);
  EXPECT_EQ(loc.counters().attitude.total(), 3u);
}

TEST(LocalizerInput, NegativeOrZeroHeightIsRefused) {
  Localizer loc(team());
  EXPECT_EQ(loc.on_altitude({1.0, -0.5}), InputResult::kOutOfRange);
  EXPECT_EQ(loc.on_altitude({1.1, 0.0}), InputResult::kOutOfRange);
  EXPECT_EQ(loc.on_altitude({1.2, kNaN}), InputResult::kNonFinite);
  EXPECT_EQ(loc.counters().altitude.total(), 3u);
}

TEST(LocalizerInput, AbsurdVelocityIsRefused) {
  Localizer loc(team());
  EXPECT_EQ(loc.on_velocity({1.0, Eigen::Vector3d(kInf, 0.0, 0.0)}), InputResult::kNonFinite);
  EXPECT_EQ(loc.on_velocity({1.0, Eigen::Vector3d(500.0, 0.0, 0.0)}), InputResult::kOutOfRange);
  EXPECT_EQ(loc.counters().velocity.total(), 2u);
}

TEST(LocalizerInput, RefusedFramesChangeNothing) {
  Localizer loc(team());
  hover(loc, 0.0);
  InputResult why = InputResult::kAccepted;
  CameraFrame f = frame(0.0, std::vector<Eigen::Vector2d>(97, Eigen::Vector2d(100.0, 100.0)));
  EXPECT_FALSE(loc.on_camera(f, &why));
  EXPECT_EQ(why, InputResult::kWrongSize);
  f = frame(0.0, {Eigen::Vector2d(kNaN, 1.0)});
  EXPECT_FALSE(loc.on_camera(f, &why));
  EXPECT_EQ(why, InputResult::kNonFinite);
  f = frame(0.0, {Eigen::Vector2d(1e6, 1.0)});
  EXPECT_FALSE(loc.on_camera(f, &why));
  EXPECT_EQ(why, InputResult::kOutOfRange);
  f = frame(0.0);
  f.intrinsics.fx_px = -320.0;
  EXPECT_FALSE(loc.on_camera(f, &why));
  EXPECT_EQ(why, InputResult::kOutOfRange);
  f = frame(kInf);
  EXPECT_FALSE(loc.on_camera(f, &why));
  EXPECT_EQ(why, InputResult::kNonFinite);
  EXPECT_EQ(loc.counters().frames, 0u);
  EXPECT_EQ(loc.counters().camera.total(), 5u);

  ASSERT_TRUE(loc.on_camera(frame(0.0)));
  EXPECT_FALSE(loc.on_camera(frame(0.0), &why)) << "same time twice";
  EXPECT_EQ(why, InputResult::kOutOfOrder);
  EXPECT_EQ(loc.counters().frames, 1u);
}

TEST(LocalizerInput, OneEstimatePerConfiguredRobotInConfigOrder) {
  Localizer loc(team());
  hover(loc, 0.0);
  const auto est = loc.on_camera(frame(0.0, {Eigen::Vector2d(320.0, 240.0)}));
  ASSERT_TRUE(est);
  ASSERT_EQ(est->ugvs.size(), 2u);
  EXPECT_EQ(est->ugvs[0].robot_id, 3u);
  EXPECT_EQ(est->ugvs[1].robot_id, 7u);
  EXPECT_EQ(est->points, 1);
  EXPECT_EQ(est->points_used, 1);
}

TEST(LocalizerInput, WithoutUavStateNothingIsMeasuredAndEveryUgvIsLost) {
  Localizer loc(team());
  for (double t : {0.0, 0.5, 1.0}) {
    const auto est = loc.on_camera(frame(t, {Eigen::Vector2d(320.0, 240.0)}));
    ASSERT_TRUE(est);
    EXPECT_FALSE(est->uav_state_fresh);
    EXPECT_EQ(est->points_used, 0);
    for (const UgvEstimate& e : est->ugvs) {
      EXPECT_EQ(e.status, TrackStatus::kLost);
      EXPECT_FALSE(e.heading_valid);
      EXPECT_NEAR(e.since_update_s, t, 1e-12) << "since the first frame";
      EXPECT_GE(e.covariance_c_m2(0, 0), 1e5) << "nothing known";
    }
  }
  EXPECT_EQ(loc.counters().frames_without_uav_state, 3u);
}

TEST(LocalizerInput, StaleAttitudeStopsMeasurementsButNotFrames) {
  Localizer loc(team());
  hover(loc, 0.0);
  EXPECT_TRUE(loc.on_camera(frame(0.1, {Eigen::Vector2d(320.0, 240.0)}))->uav_state_fresh);
  ASSERT_EQ(loc.on_altitude({0.7, 3.0}), InputResult::kAccepted);
  const auto est = loc.on_camera(frame(0.7, {Eigen::Vector2d(320.0, 240.0)}));
  ASSERT_TRUE(est);
  EXPECT_FALSE(est->uav_state_fresh) << "attitude 0.7 s old";
  EXPECT_EQ(est->points_used, 0);
}

TEST(LocalizerInput, AFrameUsesOnlySamplesStampedUpToItsTime) {
  Localizer loc(team());
  hover(loc, 0.0);
  // A newer attitude (tilted) must not be used for an older frame.
  const Eigen::Quaterniond tilted(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  ASSERT_EQ(loc.on_attitude({0.2, tilted, Eigen::Vector3d::Zero()}), InputResult::kAccepted);
  const auto est = loc.on_camera(frame(0.1));
  ASSERT_TRUE(est);
  EXPECT_TRUE(est->uav_attitude.isApprox(Eigen::Quaterniond::Identity()));
}

TEST(LocalizerInput, HeightAboveTheFeaturePlaneIsRequired) {
  LocalizerConfig c = team();
  c.feature_height_m = 3.5;  // markers above the UAV: nothing can be back-projected
  Localizer loc(c);
  hover(loc, 0.0);
  const auto est = loc.on_camera(frame(0.0, {Eigen::Vector2d(320.0, 240.0)}));
  ASSERT_TRUE(est);
  EXPECT_EQ(est->points_used, 0);
  EXPECT_EQ(loc.counters().points_unusable, 1u);
}

TEST(LocalizerInput, OdometryStampedFarPastTheUavSamplesIsRefused) {
  // Accepted, such a sample would make every honest sample of that robot out of order.
  Localizer loc(team());
  EXPECT_EQ(loc.on_odometry(odometry(3, 50.0)), InputResult::kAccepted)
      << "no UAV sample yet: nothing to compare with";
  hover(loc, 10.0);
  EXPECT_EQ(loc.on_odometry(odometry(7, 1e6)), InputResult::kOutOfRange);
  EXPECT_EQ(loc.on_odometry(odometry(7, 10.5)), InputResult::kAccepted);
  EXPECT_EQ(loc.on_odometry(odometry(7, 10.6)), InputResult::kAccepted) << "not latched";
}

}  // namespace
}  // namespace coop::localizer
