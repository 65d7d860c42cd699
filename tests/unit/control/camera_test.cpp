// Camera conventions and projection (control.md 1.1 and 1.3).
#include <gtest/gtest.h>

#include "coop/control/camera.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

TEST(ControlCamera, DefaultMountingLooksStraightDown) {
  const CameraExtrinsics camera;
  EXPECT_TRUE(camera.is_default_downward());
  const Eigen::Matrix3d R_WC = camera_to_world(Eigen::Matrix3d::Identity(), camera);
  EXPECT_TRUE(R_WC.col(2).isApprox(Eigen::Vector3d(0.0, 0.0, -1.0)));
  EXPECT_NEAR(R_WC.determinant(), 1.0, 1e-15);
}

TEST(ControlCamera, LevelHoverProjectionMatchesSection41) {
  // UAV at (0.2, 0.1, 1.5), UGV at (0.7, 0.4, 0): s = ((x - p_x)/h, -(y - p_y)/h).
  const Eigen::Matrix3d R_WC = camera_to_world(Eigen::Matrix3d::Identity(), CameraExtrinsics{});
  const ImagePoint point = project_point(Eigen::Vector3d(0.5, 0.3, -1.5), R_WC);
  ASSERT_TRUE(point.in_front);
  EXPECT_NEAR(point.p_camera_m.z(), 1.5, 1e-15);
  EXPECT_NEAR(point.s.x(), 0.5 / 1.5, 1e-15);
  EXPECT_NEAR(point.s.y(), -0.3 / 1.5, 1e-15);
}

TEST(ControlCamera, ImageXFollowsBodyForwardUnderYaw) {
  // Yawed by +90 deg, body forward is world +y: a point ahead appears at positive image x.
  const Eigen::Matrix3d R_WC = camera_to_world(test::rot_z(test::kPi / 2.0), CameraExtrinsics{});
  const ImagePoint point = project_point(Eigen::Vector3d(0.0, 0.4, -2.0), R_WC);
  EXPECT_NEAR(point.s.x(), 0.2, 1e-15);
  EXPECT_NEAR(point.s.y(), 0.0, 1e-15);
}

TEST(ControlCamera, PointBehindCameraIsFlaggedWithZeroImagePoint) {
  const Eigen::Matrix3d R_WC = camera_to_world(Eigen::Matrix3d::Identity(), CameraExtrinsics{});
  const ImagePoint behind = project_point(Eigen::Vector3d(0.3, 0.1, 1.0), R_WC);
  EXPECT_FALSE(behind.in_front);
  EXPECT_TRUE(behind.s.isZero(0.0));
  EXPECT_NEAR(behind.p_camera_m.z(), -1.0, 1e-15);
  const ImagePoint on_plane = project_point(Eigen::Vector3d(0.3, 0.1, 0.0), R_WC);
  EXPECT_FALSE(on_plane.in_front);
  EXPECT_TRUE(on_plane.s.allFinite());
}

TEST(ControlCamera, BatchProjectionEqualsSinglePointProjection) {
  test::Random random(31);
  const test::Scene scene = test::random_scene(random, 8, true, true);
  const Vector3dList r = test::relative_positions(scene);
  const Eigen::Matrix3d R_WC = camera_to_world(scene.R_A, scene.camera);
  Vector2dList s;
  std::vector<double> depth;
  EXPECT_EQ(project_points(r, R_WC, s, depth), r.size());
  ASSERT_EQ(s.size(), r.size());
  for (std::size_t i = 0; i < r.size(); ++i) {
    const ImagePoint point = project_point(r[i], R_WC);
    EXPECT_EQ(s[i], point.s);
    EXPECT_EQ(depth[i], point.p_camera_m.z());
  }
}

TEST(ControlCamera, CameraCentreIncludesRotatedOffset) {
  CameraExtrinsics camera;
  camera.t_BC_m = Eigen::Vector3d(0.1, 0.0, -0.05);
  const Eigen::Vector3d p_c =
      camera_centre_world(Eigen::Vector3d(1.0, 2.0, 3.0), test::rot_z(test::kPi / 2.0), camera);
  EXPECT_LT((p_c - Eigen::Vector3d(1.0, 2.1, 2.95)).norm(), 1e-15);
  EXPECT_FALSE(camera.is_default_downward());
}

}  // namespace
}  // namespace coop::control
