// Downward camera: pinhole projection, field of view, misses, false positives, shuffling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::quiet_config;

WorldConfig camera_config() {
  WorldConfig config = quiet_config();
  config.ideal_kinematics = true;  // the UAV stays exactly where it is put
  config.uav.position_m = Eigen::Vector3d(0.0, 0.0, 2.0);
  config.sensors.camera.rate_hz = config.physics_hz;
  return config;
}

void add_ugv(WorldConfig& config, std::uint32_t id, double x, double y) {
  UgvConfig ugv;
  ugv.id = id;
  ugv.position_m = Eigen::Vector2d(x, y);
  config.ugvs.push_back(ugv);
}

TEST(Camera, ImagePointsFollowThePinholeModel) {
  WorldConfig config = camera_config();
  add_ugv(config, 1, 0.5, 0.25);
  World world(config);
  const CameraFeatures& frame = world.step().camera.sample;
  ASSERT_EQ(frame.points.size(), 1U);
  // Level, yaw 0, R_BC = diag(1, -1, -1): X = 0.5, Y = -0.25, Z = 2.
  EXPECT_NEAR(frame.points[0].u_px, 320.0 + 320.0 * 0.25, 1e-12);
  EXPECT_NEAR(frame.points[0].v_px, 240.0 - 320.0 * 0.125, 1e-12);
  EXPECT_EQ(frame.width_px, 640U);
  EXPECT_EQ(frame.fx_px, 320.0);
}

TEST(Camera, PointsOutsideTheFieldOfViewAreDropped) {
  WorldConfig config = camera_config();
  add_ugv(config, 1, 0.0, 0.0);
  add_ugv(config, 2, 2.5, 0.0);   // u = 720 > 640
  add_ugv(config, 3, 0.0, -1.8);  // v = 528 > 480
  add_ugv(config, 4, 1.9, 1.4);   // inside: u = 624, v = 16
  World world(config);
  const CameraFeatures& frame = world.step().camera.sample;
  EXPECT_EQ(frame.points.size(), 2U);
  EXPECT_NEAR(config.sensors.camera.horizontal_fov_rad(), 3.14159265358979 / 2.0, 1e-12);
}

TEST(Camera, PointsBehindTheCameraAreDropped) {
  WorldConfig config = camera_config();
  config.ideal_kinematics = false;  // the ideal UAV is always level
  add_ugv(config, 1, 0.0, 0.0);
  World world(config);
  QuadrotorState upside_down = world.uav_state();
  upside_down.attitude = Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitX());
  world.set_uav_state(upside_down);
  EXPECT_TRUE(world.step().camera.sample.points.empty());
}

TEST(Camera, NoisyPointsStayInsideTheImage) {
  WorldConfig config = camera_config();
  config.sensors.camera.pixel_sigma_px = 5.0;
  config.sensors.camera.false_positives_per_frame = 2.0;
  add_ugv(config, 1, 1.99, 1.49);  // at the image corner
  add_ugv(config, 2, 0.0, 0.0);
  World world(config);
  for (int k = 0; k < 2000; ++k) {
    for (const ImagePoint& p : world.step().camera.sample.points) {
      ASSERT_GE(p.u_px, 0.0);
      ASSERT_LT(p.u_px, 640.0);
      ASSERT_GE(p.v_px, 0.0);
      ASSERT_LT(p.v_px, 480.0);
    }
  }
}

TEST(Camera, PixelNoiseHasTheConfiguredSigma) {
  WorldConfig config = camera_config();
  config.sensors.camera.pixel_sigma_px = 1.5;
  add_ugv(config, 1, 0.0, 0.0);
  World world(config);
  double sum_sq = 0.0;
  int count = 0;
  for (int k = 0; k < 20000; ++k) {
    for (const ImagePoint& p : world.step().camera.sample.points) {
      sum_sq += (p.u_px - 320.0) * (p.u_px - 320.0);
      ++count;
    }
  }
  ASSERT_EQ(count, 20000);
  EXPECT_NEAR(std::sqrt(sum_sq / count), 1.5, 0.03);
}

TEST(Camera, MissProbabilityDropsThatShareOfDetections) {
  WorldConfig config = camera_config();
  config.sensors.camera.miss_probability = 0.3;
  add_ugv(config, 1, 0.0, 0.0);
  World world(config);
  int seen = 0;
  for (int k = 0; k < 10000; ++k) {
    seen += static_cast<int>(world.step().camera.sample.points.size());
  }
  EXPECT_NEAR(seen / 10000.0, 0.7, 0.02);
}

TEST(Camera, FalsePositivesArriveAtTheConfiguredRate) {
  WorldConfig config = camera_config();
  config.sensors.camera.false_positives_per_frame = 1.5;
  World world(config);
  int seen = 0;
  for (int k = 0; k < 10000; ++k) {
    seen += static_cast<int>(world.step().camera.sample.points.size());
  }
  EXPECT_NEAR(seen / 10000.0, 1.5, 0.05);
}

TEST(Camera, PointsAreShuffledAndCarryNoIdentity) {
  WorldConfig config = camera_config();
  for (std::uint32_t i = 0; i < 6; ++i) {
    add_ugv(config, 10 + i, -0.75 + 0.3 * i, 0.1 * i);
  }
  World world(config);
  std::set<std::vector<double>> orders;
  for (int k = 0; k < 50; ++k) {
    std::vector<double> us;
    for (const ImagePoint& p : world.step().camera.sample.points) {
      us.push_back(p.u_px);
    }
    ASSERT_EQ(us.size(), 6U);
    orders.insert(us);
  }
  EXPECT_GT(orders.size(), 10U);
}

TEST(Camera, MaxPointsCapsTheList) {
  WorldConfig config = camera_config();
  config.sensors.camera.max_points = 4;
  for (std::uint32_t i = 0; i < 8; ++i) {
    add_ugv(config, i, -0.8 + 0.2 * i, 0.0);
  }
  World world(config);
  EXPECT_EQ(world.step().camera.sample.points.size(), 4U);
}

}  // namespace
}  // namespace coop::sim
