#include "drive.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace coop::ugv {
namespace {

constexpr double kPi = 3.14159265358979323846;

void check_positive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream s;
    s << "DriveParams." << field << ": must be finite and > 0 (got " << v << ")";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void validate(const DriveParams& p) {
  check_positive("wheel_radius_m", p.wheel_radius_m);
  check_positive("axle_length_m", p.axle_length_m);
  check_positive("body_radius_m", p.body_radius_m);
  check_positive("feature_offset_m", p.feature_offset_m);
  check_positive("max_wheel_speed_rad_s", p.max_wheel_speed_rad_s);
}

double wrap_angle_rad(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);
  if (wrapped <= -kPi) {
    wrapped += 2.0 * kPi;
  }
  return wrapped;
}

DriveCommand feature_velocity_to_wheels(const DriveParams& p, double heading_rad,
                                        const Eigen::Vector2d& u_m_s) {
  const double c = std::cos(heading_rad);
  const double s = std::sin(heading_rad);
  const double v = c * u_m_s.x() + s * u_m_s.y();
  const double omega = (-s * u_m_s.x() + c * u_m_s.y()) / p.feature_offset_m;
  const double half_track = 0.5 * p.axle_length_m;
  DriveCommand out;
  out.wheels.right_rad_s = (v + omega * half_track) / p.wheel_radius_m;
  out.wheels.left_rad_s = (v - omega * half_track) / p.wheel_radius_m;
  const double largest =
      std::max(std::abs(out.wheels.left_rad_s), std::abs(out.wheels.right_rad_s));
  if (largest > p.max_wheel_speed_rad_s) {
    out.scale = p.max_wheel_speed_rad_s / largest;
    out.wheels.left_rad_s *= out.scale;
    out.wheels.right_rad_s *= out.scale;
  }
  out.linear_m_s = out.scale * v;
  out.angular_rad_s = out.scale * omega;
  out.feature_velocity_m_s = out.scale * u_m_s;
  return out;
}

Eigen::Vector2d wheels_to_feature_velocity(const DriveParams& p, double heading_rad,
                                           const WheelSpeeds& w) {
  const double v = 0.5 * p.wheel_radius_m * (w.right_rad_s + w.left_rad_s);
  const double omega = p.wheel_radius_m * (w.right_rad_s - w.left_rad_s) / p.axle_length_m;
  const double c = std::cos(heading_rad);
  const double s = std::sin(heading_rad);
  return {c * v - p.feature_offset_m * s * omega, s * v + p.feature_offset_m * c * omega};
}

}  // namespace coop::ugv
