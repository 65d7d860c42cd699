/// @file
/// Dead reckoning from the wheel encoders (published on coop/ugv/odometry, idl/estimation.idl).
///
/// Frame: the robot's own odometry frame O, its pose at the first encoder sample: origin at the
/// feature point, x along the heading. Each accepted sample integrates the wheel travel since
/// the previous one, d_R = r dphi_R and d_L = r dphi_L, as the exact arc of the axle midpoint:
///   ds = (d_R + d_L) / 2,  dtheta = (d_R - d_L) / L,
///   x_axle += ds sinc(dtheta / 2) (cos, sin)(theta + dtheta / 2),  theta += dtheta,
/// and reports the feature point x_axle + b (cos theta, sin theta). The twist is the encoders'
/// wheel rates. Covariance: each wheel's travel error has variance k^2 |d| (k =
/// wheel_sigma_m_sqrt_m), propagated to the axle pose by the arc's Jacobians and then to the
/// feature point; it only grows.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "drive.hpp"
#include "ugv_types.hpp"

namespace coop::ugv {

struct OdometryParams {
  /// Wheel-travel error: variance k^2 per metre travelled by that wheel, m^(1/2).
  double wheel_sigma_m_sqrt_m = 0.01;
  /// Wheel speed beyond which an encoder sample (its rate, or its angle increment over the time
  /// since the previous sample) is absurd, rad/s. Default 4 x the Khepera's top speed.
  double max_wheel_rate_rad_s = 4.0 * 0.5 / 0.021;
};

/// Throws std::invalid_argument("OdometryParams.<field>: ...") for the first bad field.
void validate(const OdometryParams& params);

/// Odometry estimate in the odometry frame O.
struct OdometryEstimate {
  double stamp_s = 0.0;                                 ///< of the encoder sample
  Eigen::Vector2d feature_m = Eigen::Vector2d::Zero();  ///< feature point, O
  Eigen::Vector2d axle_m = Eigen::Vector2d::Zero();     ///< axle midpoint, O
  double heading_rad = 0.0;                             ///< O, wrapped to (-pi, pi]
  double linear_m_s = 0.0;                              ///< axle midpoint, body x
  double angular_rad_s = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< feature (x, y) and heading
};

class WheelOdometry {
 public:
  WheelOdometry(const DriveParams& drive, const OdometryParams& params);

  /// Validates and integrates one encoder sample (the first one only sets the reference
  /// angles). A sample whose angle increment is absurd is refused (kOutOfRange) and becomes the
  /// new reference, so that an encoder reset does not stall the odometry forever.
  InputResult update(const EncoderSample& sample);

  bool initialized() const { return initialized_; }
  const OdometryEstimate& estimate() const { return estimate_; }
  /// Accepted samples since construction.
  std::uint64_t samples() const { return samples_; }

 private:
  DriveParams drive_;
  OdometryParams params_;
  bool initialized_ = false;
  double left_angle_rad_ = 0.0;
  double right_angle_rad_ = 0.0;
  double heading_unwrapped_rad_ = 0.0;
  Eigen::Matrix3d axle_covariance_ = Eigen::Matrix3d::Zero();
  OdometryEstimate estimate_;
  std::uint64_t samples_ = 0;
};

}  // namespace coop::ugv
