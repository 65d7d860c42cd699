// UGV driver pieces without the closed loop: feedback linearization and saturation, the
// obstacle-avoidance law and registry, scan checks, input validation and configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "driver.hpp"

namespace coop::ugv {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// --- kinematics --------------------------------------------------------------------------------

TEST(FeedbackLinearization, WheelsRealizeTheCommandedFeatureVelocity) {
  const DriveParams p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  std::uniform_real_distribution<double> speed(-0.2, 0.2);
  for (int i = 0; i < 200; ++i) {
    const double heading = angle(rng);
    const Eigen::Vector2d u(speed(rng), speed(rng));
    const DriveCommand d = feature_velocity_to_wheels(p, heading, u);
    if (d.scale < 1.0) {
      continue;
    }
    EXPECT_NEAR((wheels_to_feature_velocity(p, heading, d.wheels) - u).norm(), 0.0, 1e-12);
    EXPECT_NEAR((d.feature_velocity_m_s - u).norm(), 0.0, 1e-15);
  }
}

TEST(FeedbackLinearization, SaturationScalesBothWheelsAndKeepsTheDirection) {
  const DriveParams p;
  const double heading = 0.3;
  const Eigen::Vector2d u(0.8, -0.6);  // 1 m/s, sideways-ish: far beyond the wheels
  const DriveCommand d = feature_velocity_to_wheels(p, heading, u);
  EXPECT_LT(d.scale, 1.0);
  EXPECT_NEAR(std::max(std::abs(d.wheels.left_rad_s), std::abs(d.wheels.right_rad_s)),
              p.max_wheel_speed_rad_s, 1e-9);
  const Eigen::Vector2d realized = wheels_to_feature_velocity(p, heading, d.wheels);
  EXPECT_NEAR(realized.normalized().dot(u.normalized()), 1.0, 1e-12);
  EXPECT_NEAR((realized - d.feature_velocity_m_s).norm(), 0.0, 1e-12);
  EXPECT_NEAR(realized.norm(), d.scale * u.norm(), 1e-12);
}

// --- obstacle avoidance law --------------------------------------------------------------------

TEST(ObstacleAvoidanceLaw, PaperLawMagnitudeCapAndSmoothness) {
  const OaParams p;
  EXPECT_EQ(repulsion_speed_m_s(p, 0.15), 0.0);
  EXPECT_EQ(repulsion_speed_m_s(p, 0.5), 0.0);
  EXPECT_NEAR(repulsion_speed_m_s(p, 0.1), 0.004 * std::pow(1.0 / 0.1 - 1.0 / 0.15, 2), 1e-15);
  EXPECT_EQ(repulsion_speed_m_s(p, 0.001), 0.3);  // capped
  EXPECT_EQ(repulsion_speed_m_s(p, -0.01), 0.3);  // in contact
  EXPECT_EQ(repulsion_speed_m_s(p, kNaN), 0.0);
  // C^1 at rho_0: value and slope vanish.
  const double h = 1e-6;
  EXPECT_LT(repulsion_speed_m_s(p, 0.15 - h) / h, 1e-5);
  EXPECT_LT(repulsion_speed_m_s(p, 0.15 - 0.1 * h) / (0.1 * h), 1e-6);
}

TEST(ObstacleAvoidanceLaw, RadialPushesAwayFromTheClosestReturn) {
  auto policy = make_oa_policy("radial", OaParams{});
  ObstacleView v;
  v.seen = true;
  v.offset_m = Eigen::Vector2d(0.1, 0.1);
  v.clearance_m = v.offset_m.norm() - 0.065;
  const OaResult r = policy->compute(v, Eigen::Vector2d(0.1, 0.0));
  EXPECT_TRUE(r.active);
  EXPECT_NEAR(r.norm_m_s, repulsion_speed_m_s(OaParams{}, v.clearance_m), 1e-15);
  EXPECT_NEAR(r.v_oa_m_s.normalized().dot(-v.offset_m.normalized()), 1.0, 1e-12);
  v.seen = false;
  EXPECT_FALSE(policy->compute(v, Eigen::Vector2d(0.1, 0.0)).active);
}

TEST(ObstacleAvoidanceLaw, TangentialTermOnlyRedirectsTheInwardCommand) {
  auto policy = make_oa_policy("radial_tangential", OaParams{});
  ObstacleView v;
  v.seen = true;
  v.offset_m = Eigen::Vector2d(0.15, 0.0);  // obstacle straight ahead (+x)
  v.clearance_m = 0.15 - 0.065;
  const double radial = repulsion_speed_m_s(OaParams{}, v.clearance_m);
  // Command along the obstacle: no inward part, so the law is the radial one.
  OaResult r = policy->compute(v, Eigen::Vector2d(0.0, 0.1));
  EXPECT_NEAR(r.tangential_m_s, 0.0, 1e-15);
  EXPECT_NEAR((r.v_oa_m_s - Eigen::Vector2d(-radial, 0.0)).norm(), 0.0, 1e-15);
  policy->reset();
  // Head-on at 0.1 m/s: min(radial, inward) sideways; by default counter-clockwise around the
  // obstacle, which from its -x side is toward -y.
  r = policy->compute(v, Eigen::Vector2d(0.1, 0.0));
  EXPECT_NEAR(r.tangential_m_s, std::min(radial, 0.1), 1e-15);
  EXPECT_LT(r.v_oa_m_s.y(), 0.0);
  EXPECT_NEAR(r.v_oa_m_s.x(), -radial, 1e-15);
  // A command leaning to +y picks that side when the term starts...
  policy->reset();
  r = policy->compute(v, Eigen::Vector2d(0.1, 0.01));
  EXPECT_GT(r.v_oa_m_s.y(), 0.0);
  // ... and the side is kept while the term lasts, even if the command now leans the other way.
  r = policy->compute(v, Eigen::Vector2d(0.1, -0.01));
  EXPECT_GT(r.v_oa_m_s.y(), 0.0);
}

TEST(ObstacleAvoidanceRegistry, KnowsTheBuiltinsAndRefusesUnknownNames) {
  const std::vector<std::string> names = oa_policy_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "none"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "radial"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), kDefaultOaPolicy), names.end());
  try {
    make_oa_policy("potential_field", OaParams{});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radial_tangential"), std::string::npos) << e.what();
  }
  EXPECT_THROW(register_oa_policy(
                   "radial", [](const OaParams&) { return make_oa_policy("none", OaParams{}); }),
               std::invalid_argument);
  register_oa_policy("test_none", [](const OaParams& p) { return make_oa_policy("none", p); });
  EXPECT_EQ(make_oa_policy("test_none", OaParams{})->name(), "none");
}

// --- scans -------------------------------------------------------------------------------------

ScanView scan_of(const std::vector<float>& ranges) {
  ScanView s;
  s.stamp_s = 1.0;
  s.robot_id = 1;
  s.angle_min_rad = -1.0;
  s.angle_increment_rad = 0.5;
  s.range_min_m = 0.02;
  s.range_max_m = 4.0;
  s.ranges_m = ranges.data();
  s.count = ranges.size();
  return s;
}

TEST(Scan, ClosestReturnSkipsRaysWithoutAReturn) {
  const std::vector<float> ranges = {5.0F, std::numeric_limits<float>::quiet_NaN(), 0.01F, 1.5F,
                                     0.7F};
  const ClosestReturn c = closest_return(scan_of(ranges));
  ASSERT_TRUE(c.found);
  EXPECT_FLOAT_EQ(static_cast<float>(c.range_m), 0.7F);
  EXPECT_NEAR(c.bearing_rad, -1.0 + 4 * 0.5, 1e-12);
  const std::vector<float> none = {5.0F, 5.0F};
  EXPECT_FALSE(closest_return(scan_of(none)).found);
}

TEST(Scan, MalformedScansAreRefused) {
  const std::vector<float> ranges(10, 1.0F);
  ScanView s = scan_of(ranges);
  EXPECT_EQ(check_scan(s, 360), InputResult::kAccepted);
  s.angle_increment_rad = kNaN;
  EXPECT_EQ(check_scan(s, 360), InputResult::kNonFinite);
  s = scan_of(ranges);
  s.angle_increment_rad = 0.0;
  EXPECT_EQ(check_scan(s, 360), InputResult::kOutOfRange);
  s = scan_of(ranges);
  s.range_max_m = 0.01;
  EXPECT_EQ(check_scan(s, 360), InputResult::kOutOfRange);
  EXPECT_EQ(check_scan(scan_of(ranges), 5), InputResult::kOutOfRange);  // too many rays
  const std::vector<float> empty;
  EXPECT_EQ(check_scan(scan_of(empty), 360), InputResult::kOutOfRange);
}

// --- inputs and configuration ------------------------------------------------------------------

DriverConfig config_for(std::uint32_t id) {
  DriverConfig c;
  c.robot_id = id;
  return c;
}

TEST(DriverInputs, OtherRobotsAreIgnoredWithoutCounting) {
  Driver d(config_for(2));
  VelocityCommand c;
  c.robot_id = 3;
  EXPECT_EQ(d.set_command(c), InputResult::kOtherRobot);
  EncoderSample e;
  e.robot_id = 1;
  EXPECT_EQ(d.set_encoders(e), InputResult::kOtherRobot);
  const std::vector<float> ranges(3, 1.0F);
  ScanView s = scan_of(ranges);
  s.robot_id = 7;
  EXPECT_EQ(d.set_scan(s), InputResult::kOtherRobot);
  EXPECT_EQ(d.rejected().total(), 0u);
  EXPECT_EQ(d.step(1.0).mode, DriverMode::kWaitingForEncoders);
}

TEST(DriverInputs, NonFiniteAndAbsurdSamplesAreRefusedAndCounted) {
  Driver d(config_for(1));
  VelocityCommand c;
  c.robot_id = 1;
  c.velocity_m_s = Eigen::Vector2d(kNaN, 0.0);
  EXPECT_EQ(d.set_command(c), InputResult::kNonFinite);
  c.velocity_m_s = Eigen::Vector2d(50.0, 0.0);
  EXPECT_EQ(d.set_command(c), InputResult::kOutOfRange);
  c.velocity_m_s = Eigen::Vector2d(0.1, 0.0);
  c.valid_for_s = -0.1;
  EXPECT_EQ(d.set_command(c), InputResult::kOutOfRange);
  c.valid_for_s = 0.0;
  c.stamp_s = 2.0;
  EXPECT_EQ(d.set_command(c), InputResult::kAccepted);
  c.stamp_s = 1.0;
  EXPECT_EQ(d.set_command(c), InputResult::kOutOfOrder);

  EncoderSample e;
  e.robot_id = 1;
  e.stamp_s = 0.01;
  e.left_angle_rad = kNaN;
  EXPECT_EQ(d.set_encoders(e), InputResult::kNonFinite);
  e.left_angle_rad = 0.0;
  e.right_rate_rad_s = 1e4;
  EXPECT_EQ(d.set_encoders(e), InputResult::kOutOfRange);
  e.right_rate_rad_s = 0.0;
  EXPECT_EQ(d.set_encoders(e), InputResult::kAccepted);
  e.stamp_s = 0.02;
  e.left_angle_rad = 100.0;  // a jump no wheel makes in 10 ms
  EXPECT_EQ(d.set_encoders(e), InputResult::kOutOfRange);
  e.stamp_s = 0.02;
  EXPECT_EQ(d.set_encoders(e), InputResult::kOutOfOrder);
  EXPECT_EQ(d.odometry().feature_m.norm(), 0.0);  // nothing was integrated

  const std::vector<float> ranges(3, 1.0F);
  ScanView s = scan_of(ranges);
  s.range_min_m = kNaN;
  EXPECT_EQ(d.set_scan(s), InputResult::kNonFinite);
  EXPECT_EQ(d.rejected().command, 4u);
  EXPECT_EQ(d.rejected().encoders, 4u);
  EXPECT_EQ(d.rejected().scan, 1u);
}

TEST(DriverConfig, BadFieldsAreRefusedByName) {
  struct Case {
    const char* field;
    std::function<void(DriverConfig&)> edit;
  };
  const Case cases[] = {
      {"DriveParams.feature_offset_m", [](DriverConfig& c) { c.drive.feature_offset_m = 0.0; }},
      {"DriveParams.max_wheel_speed_rad_s",
       [](DriverConfig& c) { c.drive.max_wheel_speed_rad_s = kNaN; }},
      {"OaParams.influence_m", [](DriverConfig& c) { c.oa.influence_m = -1.0; }},
      {"OdometryParams.wheel_sigma_m_sqrt_m",
       [](DriverConfig& c) { c.odometry.wheel_sigma_m_sqrt_m = -1.0; }},
      {"DriverConfig.command_timeout_s", [](DriverConfig& c) { c.command_timeout_s = 0.0; }},
      {"DriverConfig.initial_heading_rad", [](DriverConfig& c) { c.initial_heading_rad = kNaN; }},
      {"unknown obstacle-avoidance policy 'zigzag'",
       [](DriverConfig& c) { c.oa_policy = "zigzag"; }},
  };
  for (const Case& c : cases) {
    DriverConfig config;
    c.edit(config);
    try {
      Driver d(config);
      ADD_FAILURE() << c.field << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos)
          << c.field << ": got '" << e.what() << "'";
    }
  }
}

TEST(DriverOdometry, CovarianceGrowsWithTravel) {
  Driver d(config_for(1));
  double previous_trace = 0.0;
  for (int k = 0; k <= 300; ++k) {
    EncoderSample e;
    e.robot_id = 1;
    e.stamp_s = 0.01 * (k + 1);
    e.left_angle_rad = 0.08 * k;
    e.right_angle_rad = 0.1 * k;
    e.left_rate_rad_s = 8.0;
    e.right_rate_rad_s = 10.0;
    ASSERT_EQ(d.set_encoders(e), InputResult::kAccepted);
    const double trace = d.odometry().covariance.trace();
    EXPECT_GE(trace, previous_trace - 1e-18);
    previous_trace = trace;
  }
  EXPECT_GT(previous_trace, 0.0);
  const Eigen::Matrix3d& P = d.odometry().covariance;
  EXPECT_NEAR((P - P.transpose()).norm(), 0.0, 1e-15);
  EXPECT_GT(P.determinant(), -1e-30);
}

TEST(DriverInputs, CommandStampedFarPastTheLatestStepIsRefused) {
  // Accepted, it would stay fresh that long and shut out every honest command stamped before it.
  Driver d(config_for(1));
  d.step(5.0);
  VelocityCommand c;
  c.robot_id = 1;
  c.velocity_m_s = Eigen::Vector2d(0.1, 0.0);
  c.stamp_s = 5.0 + 1e6;
  EXPECT_EQ(d.set_command(c), InputResult::kOutOfRange);
  c.stamp_s = 5.5;
  EXPECT_EQ(d.set_command(c), InputResult::kAccepted) << "within the lead, and not latched";
  EXPECT_EQ(d.rejected().command, 1u);
}

}  // namespace
}  // namespace coop::ugv
