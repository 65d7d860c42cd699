#include "coop/control/camera.hpp"

namespace coop::control {

Eigen::Matrix3d default_R_BC() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }

bool CameraExtrinsics::is_default_downward() const {
  return R_BC == default_R_BC() && t_BC_m.isZero(0.0);
}

Eigen::Matrix3d camera_to_world(const Eigen::Matrix3d& R_A, const CameraExtrinsics& camera) {
  return R_A * camera.R_BC;
}

Eigen::Vector3d camera_centre_world(const Eigen::Vector3d& p_A_m, const Eigen::Matrix3d& R_A,
                                    const CameraExtrinsics& camera) {
  return p_A_m + R_A * camera.t_BC_m;
}

ImagePoint project_point(const Eigen::Vector3d& r_world_m, const Eigen::Matrix3d& R_WC) {
  ImagePoint point;
  point.p_camera_m = R_WC.transpose() * r_world_m;
  point.in_front = point.p_camera_m.z() > 0.0;
  if (point.in_front) {
    point.s = point.p_camera_m.head<2>() / point.p_camera_m.z();
  }
  return point;
}

std::size_t project_points(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_WC,
                           Vector2dList& s, std::vector<double>& depth_m) {
  const std::size_t n = r_world_m.size();
  s.resize(n);
  depth_m.resize(n);
  std::size_t in_front = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const ImagePoint point = project_point(r_world_m[i], R_WC);
    s[i] = point.s;
    depth_m[i] = point.p_camera_m.z();
    in_front += point.in_front ? 1 : 0;
  }
  return in_front;
}

}  // namespace coop::control
