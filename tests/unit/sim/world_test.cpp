// World: determinism, stale commands and safe defaults, ideal-kinematics mode, ground truth.
#include "coop/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::add_ugv_at_axle;
using testing::drive_all;
using testing::hold_hover;
using testing::quiet_config;

constexpr double kPi = 3.14159265358979323846;

// Default (noisy) sensors, gusty wind, four UGVs and two obstacles.
WorldConfig busy_config(std::uint64_t seed) {
  WorldConfig config;
  config.seed = seed;
  config.wind.mean_m_s = Eigen::Vector3d(1.0, 0.5, 0.0);
  config.wind.turbulence_sigma_m_s = 0.3;
  config.wind.gust_rate_hz = 0.2;
  config.wind.gust_peak_m_s = 2.0;
  config.uav.position_m = Eigen::Vector3d(0.3, -0.2, 2.0);
  add_ugv_at_axle(config, 1, {0.6, 0.1}, 0.0);
  add_ugv_at_axle(config, 2, {0.05, 0.55}, 1.0);
  add_ugv_at_axle(config, 3, {-0.5, -0.1}, 2.0);
  add_ugv_at_axle(config, 4, {0.1, -0.7}, -1.0);
  config.obstacles.push_back({{1.2, 0.25}, 0.2});
  config.obstacles.push_back({{-0.9, 0.6}, 0.15});
  return config;
}

// Bytes of every double the run produced, state and sensor outputs alike.
struct Trace {
  std::vector<double> values;
  template <typename Derived>
  void add(const Eigen::MatrixBase<Derived>& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      values.push_back(m(i));
    }
  }
  void add(double x) { values.push_back(x); }
};

Trace run_busy(std::uint64_t seed, int steps) {
  World world(busy_config(seed));
  Trace trace;
  for (int k = 0; k < steps; ++k) {
    // A closed loop: the UAV is flown by a stabilizer fed from the simulator's own state, the
    // UGVs follow a schedule; both restamped every 10 ms.
    if (k % 10 == 0) {
      RotorCommand rotor;
      rotor.stamp_s = world.sim_time_s();
      rotor.rotor_speed_rad_s =
          world.uav_model().stabilize(world.uav_state(), Eigen::Vector3d(0.1, 0.0, 0.0));
      world.set_rotor_command(rotor);
      const double t = world.sim_time_s();
      drive_all(world, 10.0 + 5.0 * std::sin(t), 12.0 - 4.0 * std::cos(0.7 * t));
    }
    const StepOutput& out = world.step();
    const QuadrotorState& uav = world.uav_state();
    trace.add(uav.position_m);
    trace.add(uav.velocity_m_s);
    trace.add(uav.attitude.coeffs());
    trace.add(uav.angular_velocity_rad_s);
    for (const UgvState& ugv : world.ugv_states()) {
      trace.add(ugv.axle_position_m);
      trace.add(ugv.heading_rad);
    }
    if (out.imu.fresh) {
      trace.add(out.imu.sample.angular_velocity_rad_s);
      trace.add(out.imu.sample.specific_force_m_s2);
      trace.add(out.imu.sample.attitude.coeffs());
    }
    if (out.altimeter.fresh) {
      trace.add(out.altimeter.sample.height_m);
    }
    if (out.camera.fresh) {
      for (const ImagePoint& p : out.camera.sample.points) {
        trace.add(p.u_px);
        trace.add(p.v_px);
      }
    }
    for (const UgvOutput& ugv : out.ugvs) {
      if (ugv.scan.fresh) {
        for (float r : ugv.scan.sample.ranges_m) {
          trace.add(r);
        }
      }
      if (ugv.encoders.fresh) {
        trace.add(ugv.encoders.sample.left_angle_rad);
        trace.add(ugv.encoders.sample.right_rate_rad_s);
      }
    }
  }
  return trace;
}

TEST(Determinism, SameSeedGivesBitIdenticalTrajectories) {
  const Trace a = run_busy(7, 5000);
  const Trace b = run_busy(7, 5000);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)), 0);
}

TEST(Determinism, DifferentSeedsDifferWithNoiseOn) {
  const Trace a = run_busy(7, 2000);
  const Trace b = run_busy(8, 2000);
  std::size_t differing = 0;
  const std::size_t n = std::min(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < n; ++i) {
    differing += a.values[i] != b.values[i];
  }
  EXPECT_GT(differing, n / 2);
}

TEST(Determinism, NoiseFreeRunDoesNotDependOnTheSeed) {
  WorldConfig a_config = quiet_config();
  add_ugv_at_axle(a_config, 1, {0.5, 0.0}, 0.0);
  WorldConfig b_config = a_config;
  a_config.seed = 1;
  b_config.seed = 2;
  World a(a_config);
  World b(b_config);
  for (int k = 0; k < 1000; ++k) {
    drive_all(a, 10.0, 11.0);
    drive_all(b, 10.0, 11.0);
    const StepOutput& out_a = a.step();
    const StepOutput& out_b = b.step();
    ASSERT_EQ(out_a.camera.fresh, out_b.camera.fresh);
    if (out_a.camera.fresh) {
      ASSERT_EQ(out_a.camera.sample.points.size(), out_b.camera.sample.points.size());
    }
    ASSERT_EQ(a.ugv_states()[0].axle_position_m, b.ugv_states()[0].axle_position_m);
  }
}

TEST(StaleCommands, StaleWheelCommandStopsTheUgvAndIsCounted) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 3, {0.0, 0.0}, 0.0);
  World world(config);
  drive_all(world, 20.0, 20.0);  // stamped at t = 0, then never again
  for (int k = 0; k < 1500; ++k) {
    world.step();
  }
  const UgvState& ugv = world.ugv_states()[0];
  EXPECT_EQ(ugv.left_wheel_rad_s, 0.0);
  EXPECT_EQ(ugv.right_wheel_rad_s, 0.0);
  EXPECT_EQ(world.stats().ugv_stale_events, 1U);
  // Fresh while now - stamp <= 0.2 s: steps 0..200; safe from step 201 on.
  EXPECT_EQ(world.stats().ugv_safe_steps, 1500U - 201U);
  EXPECT_EQ(world.stats().ugv_commands_fresh, 0U);
  const Eigen::Vector2d parked = ugv.axle_position_m;
  world.step();
  EXPECT_EQ(world.ugv_states()[0].axle_position_m, parked);
}

TEST(StaleCommands, FreshCommandsAreNeverReplaced) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 3, {0.0, 0.0}, 0.0);
  World world(config);
  for (int k = 0; k < 2000; ++k) {
    if (k % 50 == 0) {
      drive_all(world, 5.0, 5.0);
      hold_hover(world);
    }
    world.step();
  }
  EXPECT_EQ(world.stats().ugv_stale_events, 0U);
  EXPECT_EQ(world.stats().ugv_safe_steps, 0U);
  EXPECT_EQ(world.stats().uav_stale_events, 0U);
  EXPECT_EQ(world.stats().uav_safe_steps, 0U);
  EXPECT_TRUE(world.stats().uav_command_fresh);
}

TEST(StaleCommands, NoCommandYetRunsTheSafeDefaultWithoutAStaleEvent) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 3, {0.0, 0.0}, 0.0);
  World world(config);
  for (int k = 0; k < 100; ++k) {
    world.step();
  }
  EXPECT_EQ(world.stats().uav_stale_events, 0U);
  EXPECT_EQ(world.stats().ugv_stale_events, 0U);
  EXPECT_EQ(world.stats().uav_safe_steps, 100U);
  EXPECT_EQ(world.stats().ugv_safe_steps, 100U);
}

TEST(StaleCommands, StaleRotorCommandMakesTheUavHover) {
  WorldConfig config = quiet_config();
  config.uav.position_m.z() = 3.0;
  World world(config);
  RotorCommand sink;  // 10 % below trim: the UAV starts to descend
  sink.rotor_speed_rad_s.fill(0.9 * world.uav_model().hover_speed_rad_s());
  for (int k = 0; k < 500; ++k) {
    sink.stamp_s = world.sim_time_s();
    world.set_rotor_command(sink);
    world.step();
  }
  ASSERT_LT(world.uav_state().velocity_m_s.z(), -0.5);
  for (int k = 0; k < 5000; ++k) {
    world.step();
  }
  EXPECT_EQ(world.stats().uav_stale_events, 1U);
  EXPECT_FALSE(world.stats().uav_command_fresh);
  EXPECT_LT(world.uav_state().velocity_m_s.norm(), 0.01);
  EXPECT_GT(world.uav_state().position_m.z(), 1.5);
  EXPECT_FALSE(world.uav_state().on_ground);
}

TEST(StaleCommands, LandSafeModeBringsTheUavDown) {
  WorldConfig config = quiet_config();
  config.uav.position_m.z() = 1.0;
  config.uav_safe_mode = UavSafeMode::kLand;
  World world(config);
  for (int k = 0; k < 4000; ++k) {
    world.step();
  }
  EXPECT_TRUE(world.uav_state().on_ground);
  EXPECT_LT(world.uav_state().rotor_speed_rad_s[0], 1.0);  // rotors stopped after touchdown
}

TEST(StaleCommands, HoldTrimSafeModeSpinsEveryRotorAtHoverSpeed) {
  WorldConfig config = quiet_config();
  config.uav_safe_mode = UavSafeMode::kHoldTrim;
  World world(config);
  for (int k = 0; k < 1000; ++k) {
    world.step();
  }
  for (double speed : world.uav_state().rotor_speed_rad_s) {
    EXPECT_DOUBLE_EQ(speed, world.uav_model().hover_speed_rad_s());
  }
  EXPECT_NEAR(world.uav_state().position_m.z(), 1.5, 1e-9);
}

TEST(StaleCommands, VelocityCommandValidForOverridesTheTimeout) {
  WorldConfig config = quiet_config();
  config.ideal_kinematics = true;
  World world(config);
  UavVelocityCommand command;
  command.velocity_m_s = Eigen::Vector3d(1.0, 0.0, 0.0);
  command.valid_for_s = 0.05;
  world.set_uav_velocity_command(command);
  for (int k = 0; k < 1000; ++k) {
    world.step();
  }
  // Moves during steps 0..50 (now - stamp <= 0.05 s), then holds.
  EXPECT_NEAR(world.uav_state().position_m.x(), 0.051, 1e-12);
  EXPECT_EQ(world.stats().uav_stale_events, 1U);
}

TEST(Commands, BadCommandsAreRefusedAndCounted) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 3, {0.0, 0.0}, 0.0);
  World world(config);
  EXPECT_FALSE(world.set_wheel_command({99, 0.0, 1.0, 1.0}));          // unknown id
  EXPECT_FALSE(world.set_wheel_command({3, 0.0, std::nan(""), 1.0}));  // NaN
  EXPECT_FALSE(world.set_uav_velocity_command(UavVelocityCommand{}));  // wrong mode
  EXPECT_TRUE(world.set_wheel_command({3, 1.0, 1.0, 1.0}));
  EXPECT_FALSE(world.set_wheel_command({3, 0.5, 1.0, 1.0}));  // older stamp
  RotorCommand rotor;
  rotor.rotor_speed_rad_s = {1.0, std::numeric_limits<double>::infinity(), 1.0, 1.0};
  EXPECT_FALSE(world.set_rotor_command(rotor));
  EXPECT_EQ(world.stats().rejected_commands, 5U);
}

TEST(IdealKinematics, UavFollowsItsVelocityCommandWithLevelAttitude) {
  WorldConfig config = quiet_config();
  config.ideal_kinematics = true;
  config.uav.position_m = Eigen::Vector3d(0.2, 0.1, 1.5);
  World world(config);
  UavVelocityCommand command;
  command.velocity_m_s = Eigen::Vector3d(0.1, -0.2, 0.05);
  command.yaw_rate_rad_s = 0.1;
  for (int k = 0; k < 2000; ++k) {
    command.stamp_s = world.sim_time_s();
    ASSERT_TRUE(world.set_uav_velocity_command(command));
    world.step();
  }
  const QuadrotorState& uav = world.uav_state();
  EXPECT_LT((uav.position_m - Eigen::Vector3d(0.4, -0.3, 1.6)).norm(), 1e-12);
  EXPECT_EQ(uav.velocity_m_s, command.velocity_m_s);
  const Eigen::Vector3d z_body = uav.attitude * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(z_body.z(), 1.0, 1e-15);
  EXPECT_NEAR(Eigen::AngleAxisd(uav.attitude).angle(), 0.2, 1e-12);
}

TEST(IdealKinematics, UgvFeaturePointsAreSingleIntegrators) {
  WorldConfig config = quiet_config();
  config.ideal_kinematics = true;
  const std::vector<Eigen::Vector2d> starts{{0.6, 0.1}, {0.05, 0.55}, {-0.5, -0.1}, {0.1, -0.7}};
  for (std::size_t i = 0; i < starts.size(); ++i) {
    config.ugvs.push_back({static_cast<std::uint32_t>(i + 1), starts[i], 0.5 * i});
  }
  World world(config);
  const std::vector<Eigen::Vector2d> velocities{
      {0.1, 0.0}, {0.0, 0.1}, {-0.05, 0.05}, {0.08, -0.02}};
  for (int k = 0; k < 3000; ++k) {
    for (std::size_t i = 0; i < starts.size(); ++i) {
      ASSERT_TRUE(world.set_ugv_velocity_command(
          {static_cast<std::uint32_t>(i + 1), world.sim_time_s(), velocities[i], 0.0}));
    }
    world.step();
  }
  for (std::size_t i = 0; i < starts.size(); ++i) {
    EXPECT_LT((world.ugv_feature_m(i) - (starts[i] + 3.0 * velocities[i])).norm(), 1e-12);
  }
  EXPECT_EQ(world.stats().contacts, 0U);
}

TEST(IdealKinematics, RotorAndWheelCommandsAreRefused) {
  WorldConfig config = quiet_config();
  config.ideal_kinematics = true;
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  World world(config);
  EXPECT_FALSE(world.set_rotor_command(RotorCommand{}));
  EXPECT_FALSE(world.set_wheel_command({1, 0.0, 1.0, 1.0}));
  EXPECT_TRUE(world.set_ugv_velocity_command({1, 0.0, {0.1, 0.0}, 0.0}));
}

TEST(GroundTruth, ReportsFeaturePointAxleHeadingAndObstacles) {
  WorldConfig config = quiet_config();
  config.ugvs.push_back({7, {1.0, 2.0}, kPi / 2.0});
  config.obstacles.push_back({{3.0, 3.0}, 0.4});
  World world(config);
  world.step();
  GroundTruth truth;
  world.fill_ground_truth(truth);
  ASSERT_EQ(truth.ugvs.size(), 1U);
  EXPECT_EQ(truth.ugvs[0].robot_id, 7U);
  EXPECT_LT((truth.ugvs[0].position_m - Eigen::Vector2d(1.0, 2.0)).norm(), 1e-15);
  EXPECT_LT((truth.ugvs[0].axle_position_m - Eigen::Vector2d(1.0, 2.0 - 0.05)).norm(), 1e-15);
  EXPECT_NEAR(truth.ugvs[0].heading_rad, kPi / 2.0, 1e-15);
  ASSERT_EQ(truth.obstacles.size(), 1U);
  EXPECT_EQ(truth.obstacles[0].radius_m, 0.4);
  EXPECT_EQ(truth.uav.position_m, world.uav_state().position_m);
  EXPECT_EQ(truth.sim_time_s, 0.001);
}

TEST(World, HoversInPlaceWithTrimCommands) {
  WorldConfig config = quiet_config();
  World world(config);
  for (int k = 0; k < 5000; ++k) {
    hold_hover(world);
    world.step();
  }
  EXPECT_LT((world.uav_state().position_m - config.uav.position_m).norm(), 1e-9);
}

TEST(World, StepOutputDoesNotAllocateAfterWarmUp) {
  // The capacities reserved at construction are never exceeded.
  WorldConfig config = busy_config(3);
  config.sensors.camera.false_positives_per_frame = 5.0;
  World world(config);
  const StepOutput& out = world.step();
  const std::size_t camera_capacity = out.camera.sample.points.capacity();
  const std::size_t scan_capacity = out.ugvs[0].scan.sample.ranges_m.capacity();
  for (int k = 0; k < 3000; ++k) {
    drive_all(world, 10.0, 12.0);
    world.step();
  }
  EXPECT_EQ(out.camera.sample.points.capacity(), camera_capacity);
  EXPECT_EQ(out.ugvs[0].scan.sample.ranges_m.capacity(), scan_capacity);
}

}  // namespace
}  // namespace coop::sim
