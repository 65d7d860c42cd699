// Planar laser range finder.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coop/sim/sensors.hpp"
#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::add_ugv_at_axle;
using testing::quiet_config;

constexpr double kPi = 3.14159265358979323846;

WorldConfig laser_config() {
  WorldConfig config = quiet_config();
  config.sensors.laser.rate_hz = config.physics_hz;
  return config;
}

TEST(Laser, BeamReportsAKnownObstacleAtItsKnownRange) {
  WorldConfig config = laser_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.obstacles.push_back({{1.0, 0.0}, 0.2});
  World world(config);
  const LaserScan& scan = world.step().ugvs[0].scan.sample;
  ASSERT_EQ(scan.ranges_m.size(), 241U);
  EXPECT_NEAR(scan.angle_min_rad, -2.0 * kPi / 3.0, 1e-6);
  EXPECT_NEAR(scan.angle_increment_rad, kPi / 180.0, 1e-7);
  EXPECT_FLOAT_EQ(scan.ranges_m[120], 0.8F);  // the forward ray
  // The ray 10 deg to the left: |(cos, sin) t - (1, 0)| = 0.2.
  const double a = 10.0 * kPi / 180.0;
  const double expected = std::cos(a) - std::sqrt(0.04 - std::sin(a) * std::sin(a));
  EXPECT_FLOAT_EQ(scan.ranges_m[130], static_cast<float>(expected));
  EXPECT_EQ(scan.ranges_m[150], scan.range_max_m + 1.0F);  // 30 deg: misses the cylinder
}

TEST(Laser, ScanIsInTheRobotBodyFrame) {
  WorldConfig config = laser_config();
  add_ugv_at_axle(config, 1, {2.0, 1.0}, kPi / 2.0);
  config.obstacles.push_back({{2.0, 2.5}, 0.3});  // straight ahead of a robot facing +y
  config.obstacles.push_back({{0.5, 1.0}, 0.3});  // on its left
  World world(config);
  const LaserScan& scan = world.step().ugvs[0].scan.sample;
  EXPECT_FLOAT_EQ(scan.ranges_m[120], 1.2F);
  EXPECT_FLOAT_EQ(scan.ranges_m[210], 1.2F);  // +90 deg
}

TEST(Laser, NoReturnReadsRangeMaxPlusOne) {
  WorldConfig config = laser_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.obstacles.push_back({{6.0, 0.0}, 0.5});  // beyond range_max = 4 m
  World world(config);
  for (float range : world.step().ugvs[0].scan.sample.ranges_m) {
    ASSERT_EQ(range, 5.0F);
  }
}

TEST(Laser, SeesOtherRobots) {
  WorldConfig config = laser_config();
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  add_ugv_at_axle(config, 2, {0.5, 0.0}, 1.0);
  World world(config);
  const StepOutput& out = world.step();
  EXPECT_FLOAT_EQ(out.ugvs[0].scan.sample.ranges_m[120], 0.5F - 0.065F);
  EXPECT_EQ(out.ugvs[0].scan.sample.robot_id, 1U);
  EXPECT_EQ(out.ugvs[1].scan.sample.robot_id, 2U);
}

TEST(Laser, AngularCullingMatchesBruteForce) {
  RandomStream rng(17);
  for (const double fov_rad : {2.0 * kPi, 240.0 * kPi / 180.0, 0.5}) {
    LaserConfig config;
    config.fov_rad = fov_rad;
    config.rays = 360;
    config.sigma_m = 0.0;
    config.range_max_m = 3.0;
    LaserModel model(config, 1);
    for (int scene = 0; scene < 50; ++scene) {
      std::vector<Circle> circles;
      for (int i = 0; i < 30; ++i) {
        const Eigen::Vector2d c(8.0 * rng.uniform() - 4.0, 8.0 * rng.uniform() - 4.0);
        const double r = 0.05 + 0.3 * rng.uniform();
        if (c.norm() > r + 0.01) {
          circles.push_back({c, r});
        }
      }
      const double heading = 2.0 * kPi * rng.uniform() - kPi;
      LaserScan scan;
      model.sample(Eigen::Vector2d::Zero(), heading, circles, 1, 0.0, scan);
      std::vector<double> exact;
      cast_rays_brute_force(config, Eigen::Vector2d::Zero(), heading, circles, exact);
      for (std::size_t k = 0; k < exact.size(); ++k) {
        const float expected = exact[k] >= config.range_min_m && exact[k] <= config.range_max_m
                                   ? static_cast<float>(exact[k])
                                   : static_cast<float>(config.range_max_m + 1.0);
        ASSERT_EQ(scan.ranges_m[k], expected)
            << "fov " << fov_rad << " scene " << scene << " ray " << k;
      }
    }
  }
}

TEST(Laser, ModelsWithTheSameRaysShareOneTable) {
  LaserConfig config;
  LaserConfig narrower = config;
  narrower.fov_rad = 0.5;
  LaserModel a(config, 1);
  LaserModel b(config, 2);
  LaserModel c(narrower, 3);
  EXPECT_EQ(&a.ray_directions_body(), &b.ray_directions_body());
  EXPECT_NE(&a.ray_directions_body(), &c.ray_directions_body());
  EXPECT_EQ(a.ray_directions_body(), config.ray_directions_body());
  EXPECT_EQ(c.ray_directions_body(), narrower.ray_directions_body());
  // Both seeds see the same obstacle through the one table.
  config.sigma_m = 0.0;
  LaserModel d(config, 4);
  LaserModel e(config, 5);
  const std::vector<Circle> circles{{{2.0, 0.0}, 0.5}};
  LaserScan sd;
  LaserScan se;
  d.sample(Eigen::Vector2d::Zero(), 0.3, circles, 1, 0.0, sd);
  e.sample(Eigen::Vector2d::Zero(), 0.3, circles, 1, 0.0, se);
  EXPECT_EQ(sd.ranges_m, se.ranges_m);
}

TEST(Laser, RangeNoiseHasTheConfiguredSigma) {
  LaserConfig config;
  config.sigma_m = 0.02;
  LaserModel model(config, 3);
  const std::vector<Circle> circles{{{2.0, 0.0}, 0.5}};
  LaserScan scan;
  double sum_sq = 0.0;
  for (int k = 0; k < 20000; ++k) {
    model.sample(Eigen::Vector2d::Zero(), 0.0, circles, 1, 0.0, scan);
    sum_sq += (scan.ranges_m[120] - 1.5) * (scan.ranges_m[120] - 1.5);
  }
  EXPECT_NEAR(std::sqrt(sum_sq / 20000), 0.02, 5e-4);
}

}  // namespace
}  // namespace coop::sim
