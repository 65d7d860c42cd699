// The UGV driver driving the simulator's robots (coop_sim_model World at 1 kHz physics:
// differential drive with wheel speed and acceleration limits, contacts, encoders, laser):
// velocity tracking, saturation, odometry, obstacle avoidance, stale inputs, refused inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "coop/sim/ugv.hpp"
#include "driver.hpp"
#include "ugv_world.hpp"

namespace coop::ugv {
namespace {

using testing::RobotSpec;
using testing::UgvSample;
using testing::UgvWorld;
using testing::UgvWorldOptions;

constexpr double kPi = 3.14159265358979323846;

// --- tracking ----------------------------------------------------------------------------------

struct TrackingFigures {
  double error_after_1s_m_s = 0.0;  ///< largest |realized - commanded| feature velocity after 1 s
  double error_after_3s_m_s = 0.0;
  double initial_error_m_s = 0.0;
};

TrackingFigures track_constant_velocity(bool noise, double heading_rad, const Eigen::Vector2d& u) {
  UgvWorldOptions o;
  o.noise = noise;
  o.robots = {RobotSpec{1, Eigen::Vector2d::Zero(), heading_rad}};
  UgvWorld w(o);
  TrackingFigures f;
  Eigen::Vector2d previous = w.world().ugv_feature_m(0);
  w.run(
      4.0,
      [&](double, std::size_t, VelocityCommand& c) {
        c.velocity_m_s = u;
        return true;
      },
      [&](const UgvSample& s) {
        const Eigen::Vector2d now = w.world().ugv_feature_m(0);
        const Eigen::Vector2d realized = (now - previous) / 0.01;
        previous = now;
        const double error = (realized - u).norm();
        if (s.t_s <= 0.05) {
          f.initial_error_m_s = std::max(f.initial_error_m_s, error);
        }
        if (s.t_s > 1.0) {
          f.error_after_1s_m_s = std::max(f.error_after_1s_m_s, error);
        }
        if (s.t_s > 3.0) {
          f.error_after_3s_m_s = std::max(f.error_after_3s_m_s, error);
        }
      });
  return f;
}

TEST(UgvTracking, ConstantWorldVelocityOfTheFeaturePointConverges) {
  const Eigen::Vector2d u(0.05, 0.12);
  for (const bool noise : {false, true}) {
    for (const double heading : {0.0, 2.0, kPi}) {
      const TrackingFigures f = track_constant_velocity(noise, heading, u);
      std::printf(
          "[tracking %s heading %.1f] initial error %.3f m/s, after 1 s <= %.2e m/s, "
          "after 3 s <= %.2e m/s\n",
          noise ? "noisy" : "ideal", heading, f.initial_error_m_s, f.error_after_1s_m_s,
          f.error_after_3s_m_s);
      EXPECT_LT(f.error_after_1s_m_s, 1e-3) << "heading " << heading;
      EXPECT_LT(f.error_after_3s_m_s, 1e-4) << "heading " << heading;
    }
  }
}

TEST(UgvTracking, SaturationKeepsTheDirectionOfMotion) {
  UgvWorldOptions o;
  UgvWorld w(o);
  const Eigen::Vector2d u = 1.0 * Eigen::Vector2d(std::cos(0.8), std::sin(0.8));  // 2x too fast
  Eigen::Vector2d previous = w.world().ugv_feature_m(0);
  double max_angle_error = 0.0;
  double speed = 0.0;
  double scale = 1.0;
  w.run(
      3.0,
      [&](double, std::size_t, VelocityCommand& c) {
        c.velocity_m_s = u;
        return true;
      },
      [&](const UgvSample& s) {
        const Eigen::Vector2d now = w.world().ugv_feature_m(0);
        const Eigen::Vector2d realized = (now - previous) / 0.01;
        previous = now;
        EXPECT_NEAR(s.output->drive.feature_velocity_m_s.normalized().dot(u.normalized()), 1.0,
                    1e-12);
        if (s.t_s > 1.0) {
          const double cross = realized.x() * u.y() - realized.y() * u.x();
          max_angle_error = std::max(max_angle_error, std::abs(std::atan2(cross, realized.dot(u))));
          speed = realized.norm();
          scale = s.output->drive.scale;
        }
      });
  std::printf("[saturation] scale %.3f, realized %.3f m/s, direction error <= %.2e rad\n", scale,
              speed, max_angle_error);
  EXPECT_LT(scale, 1.0);
  EXPECT_LT(max_angle_error, 1e-3);
  EXPECT_NEAR(speed, scale * u.norm(), 1e-4);
}

// --- odometry ----------------------------------------------------------------------------------

struct ArcFigures {
  double closed_form_error_m = 0.0;
  double closed_form_heading_error_rad = 0.0;
  double truth_error_m = 0.0;
};

/// Constant wheel speeds (the robot already at speed) for 10 s; the driver's odometry against
/// the closed-form arc and against the World's truth, both in the odometry frame.
ArcFigures drive_arc(bool quantized) {
  UgvWorldOptions o;
  o.robots = {RobotSpec{1, Eigen::Vector2d(0.3, -0.2), 0.7}};
  o.customize = [quantized](coop::sim::WorldConfig& c) {
    c.sensors.encoders.ticks_per_revolution = quantized ? 2765 : 0;
  };
  UgvWorld w(o);
  constexpr double kLeft = 6.0;
  constexpr double kRight = 9.0;
  coop::sim::UgvState state = w.world().ugv_states()[0];
  state.left_wheel_rad_s = kLeft;
  state.right_wheel_rad_s = kRight;
  w.world().set_ugv_state(0, state);
  Driver& driver = w.driver();
  const DriveParams p;
  const double v = 0.5 * p.wheel_radius_m * (kLeft + kRight);
  const double omega = p.wheel_radius_m * (kRight - kLeft) / p.axle_length_m;
  const double b = p.feature_offset_m;

  ArcFigures f;
  bool started = false;
  double t0 = 0.0;
  Eigen::Vector2d axle0_w;
  double heading0_w = 0.0;
  for (int k = 0; k < 10000; ++k) {
    if (k % 10 == 0) {
      w.world().set_wheel_command({1, w.world().sim_time_s(), kLeft, kRight});
    }
    const coop::sim::StepOutput& out = w.world().step();
    if (!out.ugvs[0].encoders.fresh) {
      continue;
    }
    const coop::sim::WheelEncoders& e = out.ugvs[0].encoders.sample;
    EXPECT_EQ(driver.set_encoders({e.sim_time_s, 1, e.left_angle_rad, e.right_angle_rad,
                                   e.left_rate_rad_s, e.right_rate_rad_s}),
              InputResult::kAccepted);
    const coop::sim::UgvState& truth = w.world().ugv_states()[0];
    if (!started) {
      started = true;
      t0 = e.sim_time_s;
      axle0_w = truth.axle_position_m;
      heading0_w = truth.heading_rad;
    }
    const double t = e.sim_time_s - t0;
    const double th = omega * t;
    const Eigen::Vector2d axle(-b + v / omega * std::sin(th), v / omega * (1.0 - std::cos(th)));
    const Eigen::Vector2d feature = axle + b * Eigen::Vector2d(std::cos(th), std::sin(th));
    const OdometryEstimate& odo = driver.odometry();
    f.closed_form_error_m = std::max(f.closed_form_error_m, (odo.feature_m - feature).norm());
    f.closed_form_heading_error_rad =
        std::max(f.closed_form_heading_error_rad, std::abs(wrap_angle_rad(odo.heading_rad - th)));
    // Truth in the odometry frame.
    const Eigen::Rotation2Dd to_odom(-heading0_w);
    const Eigen::Vector2d truth_axle =
        to_odom * (truth.axle_position_m - axle0_w) + Eigen::Vector2d(-b, 0.0);
    const double truth_heading = truth.heading_rad - heading0_w;
    const Eigen::Vector2d truth_feature =
        truth_axle + b * Eigen::Vector2d(std::cos(truth_heading), std::sin(truth_heading));
    f.truth_error_m = std::max(f.truth_error_m, (odo.feature_m - truth_feature).norm());
  }
  return f;
}

TEST(UgvOdometry, MatchesTheClosedFormArc) {
  const ArcFigures exact = drive_arc(false);
  const ArcFigures quantized = drive_arc(true);
  std::printf(
      "[odometry arc 10 s] unquantized: %.2e m, %.2e rad (truth %.2e m); 2765 "
      "ticks/rev: %.2e m, %.2e rad (truth %.2e m)\n",
      exact.closed_form_error_m, exact.closed_form_heading_error_rad, exact.truth_error_m,
      quantized.closed_form_error_m, quantized.closed_form_heading_error_rad,
      quantized.truth_error_m);
  EXPECT_LT(exact.closed_form_error_m, 1e-9);
  EXPECT_LT(exact.closed_form_heading_error_rad, 1e-9);
  EXPECT_LT(exact.truth_error_m, 1e-9);
  EXPECT_LT(quantized.closed_form_error_m, 2e-3);
  EXPECT_LT(quantized.closed_form_heading_error_rad, 2e-3);
}

// --- obstacle avoidance ------------------------------------------------------------------------

struct PassFigures {
  bool passed = false;           ///< the robot got beyond the cylinder
  double min_clearance_m = 1e9;  ///< truth: robot disc to cylinder surface
  double min_reported_clearance_m = 1e9;
  double oa_start_s = -1.0;
  double oa_end_s = -1.0;
  double peak_v_oa_m_s = 0.0;
  std::uint64_t contacts = 0;
  bool active_after_clear = false;  ///< v_oa non-zero after the path was clear
  double final_y_m = 0.0;
};

PassFigures pass_cylinder(const std::string& policy, bool noise, bool ideal, double offset_y_m,
                          double duration_s = 40.0) {
  UgvWorldOptions o;
  o.noise = noise;
  o.ideal_kinematics = ideal;
  o.oa_policy = policy;
  o.robots = {RobotSpec{1, Eigen::Vector2d::Zero(), 0.0}};
  o.obstacles = {coop::sim::Circle{Eigen::Vector2d(1.0, offset_y_m), 0.2}};
  UgvWorld w(o);
  PassFigures f;
  w.run(
      duration_s,
      [](double, std::size_t, VelocityCommand& c) {
        c.velocity_m_s = Eigen::Vector2d(0.1, 0.0);
        return true;
      },
      [&](const UgvSample& s) {
        const DriverOutput& out = *s.output;
        f.min_clearance_m = std::min(f.min_clearance_m, w.obstacle_clearance_m());
        if (out.min_clearance_m >= 0.0) {
          f.min_reported_clearance_m = std::min(f.min_reported_clearance_m, out.min_clearance_m);
        }
        if (out.oa.active) {
          if (f.oa_start_s < 0.0) {
            f.oa_start_s = s.t_s;
          }
          f.oa_end_s = s.t_s;
          f.peak_v_oa_m_s = std::max(f.peak_v_oa_m_s, out.oa.norm_m_s);
        }
        const Eigen::Vector2d axle = w.world().ugv_states()[0].axle_position_m;
        if (axle.x() > 1.0 + 0.2 + 0.065 + 0.2) {
          f.passed = true;
        }
        // Clear: beyond the cylinder and more than rho_0 (+ 5 cm margin) from it.
        if (f.passed && w.obstacle_clearance_m() > 0.2) {
          f.active_after_clear = f.active_after_clear || out.oa.active;
        }
      });
  f.contacts = w.world().stats().contacts;
  f.final_y_m = w.world().ugv_feature_m(0).y();
  return f;
}

void print(const char* name, const PassFigures& f) {
  std::printf(
      "[oa %s] passed %d, contacts %llu, min clearance %.4f m (reported %.4f m), OA "
      "active %.2f .. %.2f s, peak |v_oa| %.3f m/s, final y %.3f m\n",
      name, f.passed, static_cast<unsigned long long>(f.contacts), f.min_clearance_m,
      f.min_reported_clearance_m, f.oa_start_s, f.oa_end_s, f.peak_v_oa_m_s, f.final_y_m);
}

TEST(UgvObstacleAvoidance, HeadOnCylinderIsPassedWithoutContactAndOaVanishesAfter) {
  for (const bool noise : {false, true}) {
    const PassFigures f = pass_cylinder("radial_tangential", noise, false, 0.0);
    print(noise ? "radial_tangential head-on noisy" : "radial_tangential head-on ideal", f);
    EXPECT_TRUE(f.passed);
    EXPECT_EQ(f.contacts, 0u);
    EXPECT_GT(f.min_clearance_m, 0.0);
    EXPECT_GT(f.oa_start_s, 0.0);
    EXPECT_FALSE(f.active_after_clear);
  }
}

TEST(UgvObstacleAvoidance, OffsetCylinderIsPassedByThePapersRadialLaw) {
  const PassFigures f = pass_cylinder("radial", true, false, 0.15);
  print("radial offset 0.15 m noisy", f);
  EXPECT_TRUE(f.passed);
  EXPECT_EQ(f.contacts, 0u);
  EXPECT_GT(f.min_clearance_m, 0.0);
  EXPECT_FALSE(f.active_after_clear);
}

// Why the default adds a tangential term: the radial law alone balances the command exactly in
// front of a cylinder met head-on, and the robot stalls there (without contact).
TEST(UgvObstacleAvoidance, RadialLawAloneStallsHeadOn) {
  const PassFigures f = pass_cylinder("radial", false, false, 0.0, 30.0);
  print("radial head-on ideal", f);
  EXPECT_FALSE(f.passed);
  EXPECT_EQ(f.contacts, 0u);
  EXPECT_GT(f.min_clearance_m, 0.0);
}

TEST(UgvObstacleAvoidance, IdealKinematicsPassesTheCylinderToo) {
  const PassFigures f = pass_cylinder("radial_tangential", false, true, 0.0);
  print("radial_tangential head-on ideal kinematics", f);
  EXPECT_TRUE(f.passed);
  EXPECT_EQ(f.contacts, 0u);
  EXPECT_GT(f.min_clearance_m, 0.0);
  EXPECT_FALSE(f.active_after_clear);
}

// --- stale inputs ------------------------------------------------------------------------------

TEST(UgvStale, StaleCommandStopsTheRobot) {
  UgvWorldOptions o;
  o.noise = true;
  UgvWorld w(o);
  constexpr double kLast = 2.0;
  double stopped_at = -1.0;
  w.run(
      4.0,
      [](double t, std::size_t, VelocityCommand& c) {
        c.velocity_m_s = Eigen::Vector2d(0.15, 0.05);
        return t <= kLast;
      },
      [&](const UgvSample& s) {
        const DriverOutput& out = *s.output;
        if (std::abs(s.t_s - (kLast + 0.2)) < 1e-6) {
          return;  // the boundary itself (age = timeout up to round-off)
        }
        if (s.t_s > kLast + 0.2) {
          EXPECT_EQ(out.mode, DriverMode::kStoppedStaleCommand) << "t " << s.t_s;
          EXPECT_EQ(out.drive.wheels.left_rad_s, 0.0);
          EXPECT_EQ(out.drive.wheels.right_rad_s, 0.0);
          EXPECT_EQ(out.feature_velocity_m_s.norm(), 0.0);
        } else if (s.t_s > 0.5) {
          EXPECT_EQ(out.mode, DriverMode::kTracking) << "t " << s.t_s;
        }
        const coop::sim::UgvState& truth = w.world().ugv_states()[0];
        if (stopped_at < 0.0 && s.t_s > kLast && truth.left_wheel_rad_s == 0.0 &&
            truth.right_wheel_rad_s == 0.0) {
          stopped_at = s.t_s;
        }
      });
  std::printf("[stale command] wheels at rest %.2f s after the last command\n", stopped_at - kLast);
  EXPECT_GT(stopped_at, 0.0);
  EXPECT_LT(stopped_at - kLast, 0.2 + 0.3);
  EXPECT_EQ(w.driver().command_stale_events(), 1u);
}

TEST(UgvStale, StaleEncodersStopTheRobotUntilTheyReturn) {
  UgvWorldOptions o;
  UgvWorld w(o);
  bool stopped = false;
  w.run(
      5.0,
      [&](double t, std::size_t, VelocityCommand& c) {
        w.drop_encoders = t > 2.0 && t < 3.0;
        c.velocity_m_s = Eigen::Vector2d(0.1, 0.0);
        return true;
      },
      [&](const UgvSample& s) {
        if (s.t_s > 2.15 && s.t_s < 3.0) {
          EXPECT_EQ(s.output->mode, DriverMode::kStoppedStaleEncoders) << "t " << s.t_s;
          EXPECT_EQ(s.output->drive.wheels.left_rad_s, 0.0);
          stopped = true;
        }
        if (s.t_s > 3.05) {
          EXPECT_EQ(s.output->mode, DriverMode::kTracking) << "t " << s.t_s;
        }
      });
  EXPECT_TRUE(stopped);
  // Tracking resumed: the feature point moves at the command again.
  const coop::sim::UgvState& truth = w.world().ugv_states()[0];
  EXPECT_NEAR(truth.linear_speed_m_s, 0.1, 1e-3);
}

TEST(UgvStale, BlindWithoutScansItKeepsDrivingWithoutAvoidance) {
  UgvWorldOptions o;
  o.obstacles = {coop::sim::Circle{Eigen::Vector2d(0.6, 0.0), 0.1}};
  UgvWorld w(o);
  w.drop_scans = true;
  w.run(2.0, [](double, std::size_t, VelocityCommand& c) {
    c.velocity_m_s = Eigen::Vector2d(0.1, 0.0);
    return true;
  });
  const DriverOutput& out = w.driver().output();
  EXPECT_EQ(out.mode, DriverMode::kTracking);
  EXPECT_FALSE(out.scan_fresh);
  EXPECT_FALSE(out.oa.active);
  EXPECT_LT(out.min_clearance_m, 0.0);  // unknown
}

// --- refused inputs ----------------------------------------------------------------------------

TEST(UgvInputs, RefusedAndForeignSamplesAreNeverApplied) {
  UgvWorldOptions o;
  o.noise = true;
  o.obstacles = {coop::sim::Circle{Eigen::Vector2d(0.8, 0.05), 0.15}};
  UgvWorld clean(o);
  UgvWorld dirty(o);
  std::vector<DriveCommand> a;
  std::vector<DriveCommand> b;
  const auto command = [](double, std::size_t, VelocityCommand& c) {
    c.velocity_m_s = Eigen::Vector2d(0.1, 0.02);
    return true;
  };
  const std::vector<float> junk_ranges(10, 0.05F);
  clean.run(6.0, command, [&](const UgvSample& s) { a.push_back(s.output->drive); });
  dirty.run(6.0, command, [&](const UgvSample& s) {
    b.push_back(s.output->drive);
    Driver& d = dirty.driver();
    const double t = s.t_s + 0.001;
    VelocityCommand c;
    c.stamp_s = t;
    c.robot_id = 1;
    c.velocity_m_s = Eigen::Vector2d(std::nan(""), 0.0);
    EXPECT_EQ(d.set_command(c), InputResult::kNonFinite);
    c.robot_id = 2;  // another robot's command on the shared keyed topic
    c.velocity_m_s = Eigen::Vector2d(-0.3, 0.0);
    EXPECT_EQ(d.set_command(c), InputResult::kOtherRobot);
    ScanView v;
    v.stamp_s = t;
    v.robot_id = 2;  // another robot's scan, with a close return
    v.angle_min_rad = -1.0;
    v.angle_increment_rad = 0.1;
    v.range_min_m = 0.02;
    v.range_max_m = 4.0;
    v.ranges_m = junk_ranges.data();
    v.count = junk_ranges.size();
    EXPECT_EQ(d.set_scan(v), InputResult::kOtherRobot);
    v.robot_id = 1;
    v.range_max_m = std::numeric_limits<double>::infinity();
    EXPECT_EQ(d.set_scan(v), InputResult::kNonFinite);
    EncoderSample e;
    e.stamp_s = t;
    e.robot_id = 1;
    e.left_angle_rad = std::nan("");
    EXPECT_EQ(d.set_encoders(e), InputResult::kNonFinite);
  });
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].wheels.left_rad_s, b[i].wheels.left_rad_s) << "step " << i;
    ASSERT_EQ(a[i].wheels.right_rad_s, b[i].wheels.right_rad_s) << "step " << i;
  }
  EXPECT_EQ(dirty.driver().rejected().total(), 3u * a.size());
  EXPECT_EQ(clean.driver().rejected().total(), 0u);
}

}  // namespace
}  // namespace coop::ugv
