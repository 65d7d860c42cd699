#include "odometry.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace coop::ugv {
namespace {

/// Slack on the angle-increment plausibility check, rad (quantization, timing jitter).
constexpr double kAngleSlackRad = 0.05;

double sinc(double x) {
  if (std::abs(x) < 1e-4) {
    return 1.0 - x * x / 6.0;
  }
  return std::sin(x) / x;
}

}  // namespace

const char* to_string(InputResult result) {
  switch (result) {
    case InputResult::kAccepted:
      return "accepted";
    case InputResult::kOtherRobot:
      return "other robot";
    case InputResult::kNonFinite:
      return "non-finite";
    case InputResult::kOutOfRange:
      return "out of range";
    case InputResult::kOutOfOrder:
      return "out of order";
  }
  return "?";
}

void validate(const OdometryParams& p) {
  const auto fail = [](const char* field, double v) {
    std::ostringstream s;
    s << "OdometryParams." << field << ": must be finite and > 0 (got " << v << ")";
    throw std::invalid_argument(s.str());
  };
  if (!std::isfinite(p.wheel_sigma_m_sqrt_m) || p.wheel_sigma_m_sqrt_m < 0.0) {
    std::ostringstream s;
    s << "OdometryParams.wheel_sigma_m_sqrt_m: must be finite and >= 0 (got "
      << p.wheel_sigma_m_sqrt_m << ")";
    throw std::invalid_argument(s.str());
  }
  if (!std::isfinite(p.max_wheel_rate_rad_s) || p.max_wheel_rate_rad_s <= 0.0) {
    fail("max_wheel_rate_rad_s", p.max_wheel_rate_rad_s);
  }
}

WheelOdometry::WheelOdometry(const DriveParams& drive, const OdometryParams& params)
    : drive_(drive), params_(params) {
  validate(drive_);
  validate(params_);
  estimate_.axle_m = Eigen::Vector2d(-drive_.feature_offset_m, 0.0);
}

InputResult WheelOdometry::update(const EncoderSample& s) {
  if (!std::isfinite(s.stamp_s) || !std::isfinite(s.left_angle_rad) ||
      !std::isfinite(s.right_angle_rad) || !std::isfinite(s.left_rate_rad_s) ||
      !std::isfinite(s.right_rate_rad_s)) {
    return InputResult::kNonFinite;
  }
  const double max_rate = params_.max_wheel_rate_rad_s;
  if (std::abs(s.left_rate_rad_s) > max_rate || std::abs(s.right_rate_rad_s) > max_rate) {
    return InputResult::kOutOfRange;
  }
  if (!initialized_) {
    initialized_ = true;
    left_angle_rad_ = s.left_angle_rad;
    right_angle_rad_ = s.right_angle_rad;
    estimate_.stamp_s = s.stamp_s;
    estimate_.linear_m_s = 0.5 * drive_.wheel_radius_m * (s.right_rate_rad_s + s.left_rate_rad_s);
    estimate_.angular_rad_s =
        drive_.wheel_radius_m * (s.right_rate_rad_s - s.left_rate_rad_s) / drive_.axle_length_m;
    ++samples_;
    return InputResult::kAccepted;
  }
  if (!(s.stamp_s > estimate_.stamp_s)) {
    return InputResult::kOutOfOrder;
  }
  const double d_left_rad = s.left_angle_rad - left_angle_rad_;
  const double d_right_rad = s.right_angle_rad - right_angle_rad_;
  const double max_step_rad = max_rate * (s.stamp_s - estimate_.stamp_s) + kAngleSlackRad;
  if (std::abs(d_left_rad) > max_step_rad || std::abs(d_right_rad) > max_step_rad) {
    // An encoder jump (reset or glitch): refuse it and restart the increments from here.
    left_angle_rad_ = s.left_angle_rad;
    right_angle_rad_ = s.right_angle_rad;
    estimate_.stamp_s = s.stamp_s;
    return InputResult::kOutOfRange;
  }
  left_angle_rad_ = s.left_angle_rad;
  right_angle_rad_ = s.right_angle_rad;

  const double r = drive_.wheel_radius_m;
  const double L = drive_.axle_length_m;
  const double b = drive_.feature_offset_m;
  const double d_left_m = r * d_left_rad;
  const double d_right_m = r * d_right_rad;
  const double ds = 0.5 * (d_right_m + d_left_m);
  const double dtheta = (d_right_m - d_left_m) / L;
  const double theta = heading_unwrapped_rad_;
  const double mid = theta + 0.5 * dtheta;
  const double chord = ds * sinc(0.5 * dtheta);
  const double c = std::cos(mid);
  const double sn = std::sin(mid);

  // Covariance of the axle pose: F P F^T + G Q G^T (midpoint-arc Jacobians).
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -ds * sn;
  F(1, 2) = ds * c;
  Eigen::Matrix<double, 3, 2> G;  // columns: d_right, d_left
  G(0, 0) = 0.5 * c - 0.5 * ds * sn / L;
  G(0, 1) = 0.5 * c + 0.5 * ds * sn / L;
  G(1, 0) = 0.5 * sn + 0.5 * ds * c / L;
  G(1, 1) = 0.5 * sn - 0.5 * ds * c / L;
  G(2, 0) = 1.0 / L;
  G(2, 1) = -1.0 / L;
  const double k2 = params_.wheel_sigma_m_sqrt_m * params_.wheel_sigma_m_sqrt_m;
  const Eigen::Vector2d q(k2 * std::abs(d_right_m), k2 * std::abs(d_left_m));
  axle_covariance_ = F * axle_covariance_ * F.transpose() + G * q.asDiagonal() * G.transpose();

  estimate_.axle_m += chord * Eigen::Vector2d(c, sn);
  heading_unwrapped_rad_ = theta + dtheta;
  const double ch = std::cos(heading_unwrapped_rad_);
  const double sh = std::sin(heading_unwrapped_rad_);
  estimate_.heading_rad = wrap_angle_rad(heading_unwrapped_rad_);
  estimate_.feature_m = estimate_.axle_m + b * Eigen::Vector2d(ch, sh);
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J(0, 2) = -b * sh;
  J(1, 2) = b * ch;
  estimate_.covariance = J * axle_covariance_ * J.transpose();
  estimate_.stamp_s = s.stamp_s;
  estimate_.linear_m_s = 0.5 * r * (s.right_rate_rad_s + s.left_rate_rad_s);
  estimate_.angular_rad_s = r * (s.right_rate_rad_s - s.left_rate_rad_s) / L;
  ++samples_;
  return InputResult::kAccepted;
}

}  // namespace coop::ugv
