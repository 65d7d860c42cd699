// The simulated camera (noise 0) against the control library's projection (control.md 1.1,
// 1.3): same configuration, same image points.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "coop/control/camera.hpp"
#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

struct Pixel {
  double u;
  double v;
  bool operator<(const Pixel& other) const { return u < other.u || (u == other.u && v < other.v); }
};

std::vector<Pixel> expected_pixels(const World& world) {
  const CameraConfig& camera = world.config().sensors.camera;
  control::CameraExtrinsics extrinsics;
  extrinsics.R_BC = camera.R_BC;
  extrinsics.t_BC_m = camera.t_BC_m;
  const QuadrotorState& uav = world.uav_state();
  const Eigen::Matrix3d R_A = uav.attitude.toRotationMatrix();
  const Eigen::Matrix3d R_WC = control::camera_to_world(R_A, extrinsics);
  const Eigen::Vector3d p_C = control::camera_centre_world(uav.position_m, R_A, extrinsics);
  std::vector<Pixel> pixels;
  for (std::size_t i = 0; i < world.ugv_states().size(); ++i) {
    const Eigen::Vector2d x = world.ugv_feature_m(i);
    const Eigen::Vector3d r = Eigen::Vector3d(x.x(), x.y(), camera.marker_height_m) - p_C;
    const control::ImagePoint point = control::project_point(r, R_WC);
    const double u = camera.fx_px * point.s.x() + camera.cx_px;
    const double v = camera.fy_px * point.s.y() + camera.cy_px;
    if (point.in_front && point.p_camera_m.z() > camera.min_depth_m && u >= 0.0 &&
        u < camera.width_px && v >= 0.0 && v < camera.height_px) {
      pixels.push_back({u, v});
    }
  }
  std::sort(pixels.begin(), pixels.end());
  return pixels;
}

std::vector<Pixel> simulated_pixels(const CameraFeatures& frame) {
  std::vector<Pixel> pixels;
  for (const ImagePoint& p : frame.points) {
    pixels.push_back({p.u_px, p.v_px});
  }
  std::sort(pixels.begin(), pixels.end());
  return pixels;
}

WorldConfig projection_config(const Eigen::Matrix3d& R_BC, const Eigen::Vector3d& t_BC_m) {
  WorldConfig config = testing::quiet_config();
  config.sensors.camera.rate_hz = config.physics_hz;
  config.sensors.camera.R_BC = R_BC;
  config.sensors.camera.t_BC_m = t_BC_m;
  config.sensors.camera.marker_height_m = 0.05;
  const std::vector<Eigen::Vector2d> points{{0.7, 0.4}, {0.9, -0.5}, {-0.2, -0.3},
                                            {0.2, 0.6}, {-1.1, 0.9}, {1.6, 1.2},
                                            {6.0, 0.0}, {0.0, -7.0}};  // the last two: outside
  for (std::size_t i = 0; i < points.size(); ++i) {
    config.ugvs.push_back({static_cast<std::uint32_t>(i), points[i], 0.3 * i});
  }
  return config;
}

void expect_same_points(World& world, const QuadrotorState& pose, std::size_t expected_count) {
  world.set_uav_state(pose);
  const StepOutput& out = world.step();
  ASSERT_TRUE(out.camera.fresh);
  const std::vector<Pixel> expected = expected_pixels(world);
  const std::vector<Pixel> simulated = simulated_pixels(out.camera.sample);
  ASSERT_EQ(expected.size(), expected_count);
  ASSERT_EQ(simulated.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(simulated[i].u, expected[i].u, 1e-9);
    EXPECT_NEAR(simulated[i].v, expected[i].v, 1e-9);
  }
}

QuadrotorState pose(const Eigen::Vector3d& p_m, double roll, double pitch, double yaw) {
  QuadrotorState state;
  state.position_m = p_m;
  state.attitude = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  state.rotor_speed_rad_s.fill(495.6);
  return state;
}

TEST(CameraProjection, LevelHoverDefaultMountingMatchesTheControlLibrary) {
  World world(projection_config(control::default_R_BC(), Eigen::Vector3d::Zero()));
  expect_same_points(world, pose({0.2, 0.1, 1.5}, 0.0, 0.0, 0.0), 5);
}

TEST(CameraProjection, TiltedYawedPoseWithCameraOffsetMatchesTheControlLibrary) {
  World world(projection_config(control::default_R_BC(), Eigen::Vector3d(0.05, -0.02, -0.04)));
  expect_same_points(world, pose({0.3, -0.2, 2.0}, 0.08, -0.05, 0.7), 5);
}

TEST(CameraProjection, RosStyleMountingMatchesTheControlLibrary) {
  // x_C = -y_B, y_C = -x_B, z_C = -z_B.
  Eigen::Matrix3d R_BC;
  R_BC << 0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  World world(projection_config(R_BC, Eigen::Vector3d::Zero()));
  expect_same_points(world, pose({0.0, 0.0, 2.5}, -0.03, 0.1, -1.2), 6);
}

}  // namespace
}  // namespace coop::sim
