/// @file
/// Camera extrinsics and the point projection of control.md sections 1.1 and 1.3. The simulator's
/// camera model is tested against project_point(), so both sides share one definition.
#pragma once

#include <Eigen/Core>

#include "coop/control/types.hpp"

namespace coop::control {

/// R_BC of the default downward-looking mounting, diag(1, -1, -1) (control.md 1.1).
Eigen::Matrix3d default_R_BC();

/// Fixed camera extrinsics (control.md 1.1). The camera frame is optical: x right, y down,
/// z along the optical axis.
struct CameraExtrinsics {
  Eigen::Matrix3d R_BC = default_R_BC();             ///< camera axes -> body (FLU) axes
  Eigen::Vector3d t_BC_m = Eigen::Vector3d::Zero();  ///< camera centre in body coordinates, m

  /// True for exactly R_BC = diag(1, -1, -1) and t_BC = 0: the closed forms of section 4 apply.
  bool is_default_downward() const;
};

/// R_WC = R_A R_BC: camera axes -> world axes (control.md 1.1). R_A is body -> world.
Eigen::Matrix3d camera_to_world(const Eigen::Matrix3d& R_A, const CameraExtrinsics& camera);

/// p_C = p_A + R_A t_BC: camera centre in the world frame, m (control.md 1.1).
Eigen::Vector3d camera_centre_world(const Eigen::Vector3d& p_A_m, const Eigen::Matrix3d& R_A,
                                    const CameraExtrinsics& camera);

/// A point seen by the camera (control.md 1.3).
struct ImagePoint {
  Eigen::Vector3d p_camera_m = Eigen::Vector3d::Zero();  ///< P^C = (X, Y, Z), camera axes, m
  Eigen::Vector2d s = Eigen::Vector2d::Zero();  ///< (X/Z, Y/Z), normalized; zero unless in_front
  bool in_front = false;                        ///< Z > 0
};

/// Projects r = P - p_C (world axes, m) with camera rotation R_WC (camera -> world):
/// P^C = R_WC^T r, s = (X/Z, Y/Z) (control.md 1.3). Pixel coordinates are u = f_x s_x + c_x,
/// v = f_y s_y + c_y. For Z <= 0, s is left at zero and in_front is false.
ImagePoint project_point(const Eigen::Vector3d& r_world_m, const Eigen::Matrix3d& R_WC);

/// Batch form of project_point(): s[i] and depth_m[i] = Z_i for every r_world_m[i]; the outputs
/// are resized to r_world_m.size(). Points with Z_i <= 0 get s[i] = 0. Returns the number of
/// points in front of the camera.
std::size_t project_points(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_WC,
                           Vector2dList& s, std::vector<double>& depth_m);

}  // namespace coop::control
