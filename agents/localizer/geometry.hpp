/// @file
/// Geometry of the relative localizer: back-projection of an image point to the feature plane
/// (control.md 1.3 inverted), with its first-order covariance, and the 2-D rigid registration
/// of an observed point trajectory against a UGV's odometry trajectory (the motion-consistency
/// test that gives anonymous points their identity). Eigen only.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coop::localizer {

/// Wraps an angle to [-pi, pi).
double wrap_angle(double angle_rad);

/// 2-D rotation by `angle_rad` (counter-clockwise).
Eigen::Matrix2d rotation_2d(double angle_rad);

/// Pinhole intrinsics, pixels (u = fx X/Z + cx, v = fy Y/Z + cy).
struct Intrinsics {
  double fx_px = 320.0;
  double fy_px = 320.0;
  double cx_px = 320.0;
  double cy_px = 240.0;
  double width_px = 640.0;
  double height_px = 480.0;
};

/// What the back-projection of one frame needs besides the pixel.
struct ViewGeometry {
  Eigen::Matrix3d R_WC = Eigen::Matrix3d::Identity();  ///< camera -> world (R_A R_BC)
  double depth_m = 1.0;  ///< vertical distance from the camera centre down to the feature plane
  double pixel_sigma_px = 1.0;
  double attitude_sigma_rad = 0.0;  ///< per-axis attitude error (world-frame small rotation)
  double depth_sigma_m = 0.0;       ///< altimeter error
};

/// One back-projected point: r = P - p_C in world axes (r.z = -depth) and the 2x2 covariance
/// of its horizontal part from pixel, attitude and altitude errors (first order).
struct GroundPoint {
  Eigen::Vector3d r_m = Eigen::Vector3d::Zero();
  Eigen::Matrix2d covariance_m2 = Eigen::Matrix2d::Zero();
};

/// Intersects the ray of pixel (u, v) with the feature plane `depth_m` below the camera.
/// Returns nullopt when the ray does not point down by at least `min_down` (cosine of the ray
/// with -z_W), i.e. the point would be at or beyond the horizon.
std::optional<GroundPoint> back_project(double u_px, double v_px, const Intrinsics& intrinsics,
                                        const ViewGeometry& view, double min_down = 0.05);

/// Pixel of a world-axes relative position r (= P - p_C); nullopt if not in front of the camera
/// by `min_depth_m`.
std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& r_m, const Intrinsics& intrinsics,
                                       const Eigen::Matrix3d& R_WC, double min_depth_m = 0.01);

/// One time-aligned pair for the registration: where a point was seen (pseudo-world q, m: the
/// point relative to the camera plus the UAV's dead-reckoned displacement), where a UGV's
/// odometry put its feature point at the same time (its odometry frame, m), and a weight
/// (1 / variance of q - R o - t per axis, 1/m^2).
struct RegistrationSample {
  Eigen::Vector2d q_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d o_m = Eigen::Vector2d::Zero();
  double weight = 1.0;
};

/// Known offset between an odometry frame and the world, as a prior for the registration.
struct AnglePrior {
  double angle_rad = 0.0;
  double variance_rad2 = 1.0;
};

/// Best rigid fit q ~ R(phi) o + t of a sample set.
struct Registration {
  double cost = 0.0;       ///< weighted squared residual at the optimum (chi^2), incl. prior
  int dof = 0;             ///< degrees of freedom of `cost` (2 n - 3, or 2 n - 2 with a prior)
  double angle_rad = 0.0;  ///< phi: odometry frame -> world rotation
  double angle_variance_rad2 = 0.0;  ///< from the curvature of the cost at the optimum
  Eigen::Vector2d translation_m = Eigen::Vector2d::Zero();  ///< t
  double spread_m2 = 0.0;  ///< weighted mean squared distance of o from its centroid
  Eigen::Vector2d o_mean_m = Eigen::Vector2d::Zero();  ///< weighted centroid of o
  double weight_sum = 0.0;

  /// cost / dof (1 on average for a consistent pairing with the right weights).
  double normalized_cost() const { return dof > 0 ? cost / dof : 0.0; }
};

/// Weighted 2-D Procrustes fit of the samples (rotation + translation, closed form), optionally
/// with a prior on the rotation (then a 1-D minimisation). At least 2 samples; the angle
/// variance is capped at pi^2 (a stationary trajectory says nothing about phi).
Registration register_trajectory(const std::vector<RegistrationSample>& samples,
                                 const std::optional<AnglePrior>& prior = std::nullopt);

}  // namespace coop::localizer
