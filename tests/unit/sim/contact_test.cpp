// UGV contacts with obstacles and with each other: stop at the surface, no tunnelling, reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::add_ugv_at_axle;
using testing::drive_all;
using testing::quiet_config;

constexpr double kPenetrationToleranceM = 1e-9;

double max_wheel(const WorldConfig& config) { return config.ugv_params.max_wheel_speed_rad_s; }

TEST(Contact, StopsAUgvAtTheObstacleSurface) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.obstacles.push_back({{1.0, 0.0}, 0.2});
  World world(config);
  const double surface_m = 0.2 + config.ugv_params.body_radius_m;
  for (int k = 0; k < 5000; ++k) {
    drive_all(world, max_wheel(config), max_wheel(config));
    world.step();
    ASSERT_GE((world.ugv_states()[0].axle_position_m - Eigen::Vector2d(1.0, 0.0)).norm(),
              surface_m - kPenetrationToleranceM);
  }
  EXPECT_NEAR(world.ugv_states()[0].axle_position_m.x(), 1.0 - surface_m, 1e-9);
  EXPECT_TRUE(world.ugv_in_contact(0));
  EXPECT_EQ(world.stats().contacts, 1U);
  GroundTruth truth;
  world.fill_ground_truth(truth);
  EXPECT_TRUE(truth.ugvs[0].in_contact);
  EXPECT_EQ(truth.contacts, 1U);
  EXPECT_NEAR(truth.ugvs[0].linear_speed_m_s, 0.0, 1e-9);  // pushing, not moving
}

TEST(Contact, NoTunnellingThroughAThinPoleAtLowPhysicsRate) {
  WorldConfig config = quiet_config();
  config.physics_hz = 4.0;  // 12.5 cm per step at 0.5 m/s, pole only 2 cm wide
  config.sensors.imu.enabled = false;
  config.sensors.altimeter.enabled = false;
  config.sensors.velocity.enabled = false;
  config.sensors.camera.enabled = false;
  config.sensors.encoders.enabled = false;
  config.sensors.laser.enabled = false;
  config.sensors.ground_truth.enabled = false;
  config.command_timeout_s = 1.0;
  config.ugv_params.max_wheel_accel_rad_s2 = 1e6;
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.obstacles.push_back({{1.0, 0.0}, 0.01});
  World world(config);
  for (int k = 0; k < 40; ++k) {
    drive_all(world, max_wheel(config), max_wheel(config));
    world.step();
  }
  EXPECT_NEAR(world.ugv_states()[0].axle_position_m.x(), 1.0 - 0.075, 1e-9);
  EXPECT_TRUE(world.ugv_in_contact(0));
}

TEST(Contact, RobotsDrivingHeadOnAtMaxSpeedDoNotOverlap) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  add_ugv_at_axle(config, 2, {1.0, 0.0}, 3.14159265358979323846);
  World world(config);
  const double touching_m = 2.0 * config.ugv_params.body_radius_m;
  for (int k = 0; k < 3000; ++k) {
    drive_all(world, max_wheel(config), max_wheel(config));
    world.step();
    ASSERT_GE(
        (world.ugv_states()[0].axle_position_m - world.ugv_states()[1].axle_position_m).norm(),
        touching_m - kPenetrationToleranceM);
  }
  EXPECT_TRUE(world.ugv_in_contact(0));
  EXPECT_TRUE(world.ugv_in_contact(1));
  EXPECT_EQ(world.stats().contacts, 2U);  // one rising edge per robot
}

TEST(Contact, GlancingHitSlidesAroundTheObstacle) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 1, {0.0, 0.1}, 0.0);  // off-centre by 0.1 m
  config.obstacles.push_back({{1.0, 0.0}, 0.2});
  World world(config);
  bool touched = false;
  for (int k = 0; k < 8000; ++k) {
    drive_all(world, max_wheel(config), max_wheel(config));
    world.step();
    touched = touched || world.ugv_in_contact(0);
  }
  EXPECT_TRUE(touched);
  EXPECT_GT(world.ugv_states()[0].axle_position_m.x(), 1.5);  // the tangential motion survived
  EXPECT_FALSE(world.ugv_in_contact(0));
}

TEST(Contact, ContactEndsWhenTheRobotBacksOff) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.obstacles.push_back({{0.5, 0.0}, 0.2});
  World world(config);
  for (int k = 0; k < 2000; ++k) {
    drive_all(world, 10.0, 10.0);
    world.step();
  }
  ASSERT_TRUE(world.ugv_in_contact(0));
  for (int k = 0; k < 1000; ++k) {
    drive_all(world, -10.0, -10.0);
    world.step();
  }
  EXPECT_FALSE(world.ugv_in_contact(0));
  for (int k = 0; k < 2000; ++k) {
    drive_all(world, 10.0, 10.0);
    world.step();
  }
  EXPECT_TRUE(world.ugv_in_contact(0));
  EXPECT_EQ(world.stats().contacts, 2U);
}

TEST(Contact, CrowdedArenaNeverPenetrates) {
  WorldConfig config = quiet_config();
  config.sensors.laser.enabled = false;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      add_ugv_at_axle(config, static_cast<std::uint32_t>(5 * i + j), {0.3 * i, 0.3 * j},
                      0.7 * (i + j));
    }
  }
  config.obstacles.push_back({{0.45, 0.45}, 0.05});
  config.obstacles.push_back({{0.6, -0.4}, 0.2});
  World world(config);
  RandomStream rng(99);
  const double radius = config.ugv_params.body_radius_m;
  double worst_penetration_m = 0.0;
  std::vector<WheelCommand> commands(config.ugvs.size());
  for (int k = 0; k < 20000; ++k) {
    for (std::size_t i = 0; i < commands.size(); ++i) {
      if (k % 500 == 0) {
        commands[i].robot_id = config.ugvs[i].id;
        commands[i].left_rad_s = 30.0 * rng.uniform() - 10.0;
        commands[i].right_rad_s = 30.0 * rng.uniform() - 10.0;
      }
      if (k % 100 == 0) {
        commands[i].stamp_s = world.sim_time_s();
        world.set_wheel_command(commands[i]);
      }
    }
    world.step();
    const auto& ugvs = world.ugv_states();
    for (std::size_t a = 0; a < ugvs.size(); ++a) {
      for (const Circle& obstacle : config.obstacles) {
        worst_penetration_m =
            std::max(worst_penetration_m, radius + obstacle.radius_m -
                                              (ugvs[a].axle_position_m - obstacle.center_m).norm());
      }
      for (std::size_t b = a + 1; b < ugvs.size(); ++b) {
        worst_penetration_m =
            std::max(worst_penetration_m,
                     2.0 * radius - (ugvs[a].axle_position_m - ugvs[b].axle_position_m).norm());
      }
    }
  }
  EXPECT_LT(worst_penetration_m, kPenetrationToleranceM);
  EXPECT_GT(world.stats().contacts, 10U);
}

}  // namespace
}  // namespace coop::sim
