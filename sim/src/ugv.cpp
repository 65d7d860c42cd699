#include "coop/sim/ugv.hpp"

#include <algorithm>
#include <cmath>

namespace coop::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double sinc(double x) {
  if (std::abs(x) < 1e-4) {
    return 1.0 - x * x / 6.0;
  }
  return std::sin(x) / x;
}

double approach(double current, double target, double max_change) {
  return current + std::clamp(target - current, -max_change, max_change);
}

}  // namespace

double wrap_angle_rad(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);
  if (wrapped <= -kPi) {
    wrapped += 2.0 * kPi;
  }
  return wrapped;
}

Eigen::Vector2d feature_point_m(const UgvParams& params, const UgvState& state) {
  return state.axle_position_m +
         params.feature_offset_m *
             Eigen::Vector2d(std::cos(state.heading_rad), std::sin(state.heading_rad));
}

Eigen::Vector2d axle_from_feature_m(const UgvParams& params, const Eigen::Vector2d& feature_m,
                                    double heading_rad) {
  return feature_m -
         params.feature_offset_m * Eigen::Vector2d(std::cos(heading_rad), std::sin(heading_rad));
}

void step_unicycle(const UgvParams& params, UgvState& state, double left_command_rad_s,
                   double right_command_rad_s, double dt_s) {
  const double max_speed = params.max_wheel_speed_rad_s;
  const double max_change = params.max_wheel_accel_rad_s2 * dt_s;
  const double left_end = approach(
      state.left_wheel_rad_s, std::clamp(left_command_rad_s, -max_speed, max_speed), max_change);
  const double right_end = approach(
      state.right_wheel_rad_s, std::clamp(right_command_rad_s, -max_speed, max_speed), max_change);
  const double left_mean = 0.5 * (state.left_wheel_rad_s + left_end);
  const double right_mean = 0.5 * (state.right_wheel_rad_s + right_end);

  const double v_m_s = 0.5 * params.wheel_radius_m * (right_mean + left_mean);
  const double omega_rad_s =
      params.wheel_radius_m * (right_mean - left_mean) / params.axle_length_m;
  const double turn_rad = omega_rad_s * dt_s;
  const double mid_heading = state.heading_rad + 0.5 * turn_rad;
  const double chord_m = v_m_s * dt_s * sinc(0.5 * turn_rad);
  state.axle_position_m += chord_m * Eigen::Vector2d(std::cos(mid_heading), std::sin(mid_heading));
  state.heading_rad = wrap_angle_rad(state.heading_rad + turn_rad);

  state.left_angle_rad += left_mean * dt_s;
  state.right_angle_rad += right_mean * dt_s;
  state.left_wheel_rad_s = left_end;
  state.right_wheel_rad_s = right_end;
  state.linear_speed_m_s = v_m_s;
  state.angular_speed_rad_s = omega_rad_s;
}

void step_feature_integrator(const UgvParams& params, UgvState& state,
                             const Eigen::Vector2d& feature_velocity_m_s, double dt_s) {
  const double b = params.feature_offset_m;
  const Eigen::Vector2d feature_start = feature_point_m(params, state);
  const Eigen::Vector2d feature_end = feature_start + feature_velocity_m_s * dt_s;
  const double heading_start = state.heading_rad;
  double heading_end = heading_start;
  const double speed_m_s = feature_velocity_m_s.norm();
  if (speed_m_s > 0.0) {
    // phi = theta - beta obeys d(phi)/dt = -(|u| / b) sin(phi): tan(phi / 2) decays exponentially.
    const double beta = std::atan2(feature_velocity_m_s.y(), feature_velocity_m_s.x());
    const double phi_start = wrap_angle_rad(heading_start - beta);
    const double phi_end =
        2.0 * std::atan(std::tan(0.5 * phi_start) * std::exp(-speed_m_s * dt_s / b));
    heading_end = beta + phi_end;
  }
  const double turn_rad = wrap_angle_rad(heading_end - heading_start);
  const Eigen::Vector2d axle_end = axle_from_feature_m(params, feature_end, heading_end);
  const double mid_heading = heading_start + 0.5 * turn_rad;
  const double v_m_s = (axle_end - state.axle_position_m)
                           .dot(Eigen::Vector2d(std::cos(mid_heading), std::sin(mid_heading))) /
                       dt_s;
  const double omega_rad_s = turn_rad / dt_s;
  const double half_track = 0.5 * params.axle_length_m;
  state.right_wheel_rad_s = (v_m_s + omega_rad_s * half_track) / params.wheel_radius_m;
  state.left_wheel_rad_s = (v_m_s - omega_rad_s * half_track) / params.wheel_radius_m;
  state.right_angle_rad += state.right_wheel_rad_s * dt_s;
  state.left_angle_rad += state.left_wheel_rad_s * dt_s;
  state.axle_position_m = axle_end;
  state.heading_rad = wrap_angle_rad(heading_end);
  state.linear_speed_m_s = v_m_s;
  state.angular_speed_rad_s = omega_rad_s;
}

}  // namespace coop::sim
