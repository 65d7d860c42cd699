/// @file
/// Differential-drive kinematics of the UGV as its on-board software models it, and the
/// feedback linearization of the point at distance b ahead of the axle (control.md 1.4): the
/// point the camera sees as the UGV and whose world velocity v_G,i the controller commands.
///
///   x_f = x_axle + b (cos theta, sin theta)
///   dx_f/dt = [cos theta, -b sin theta; sin theta, b cos theta] (v, omega)
///   => v = cos theta u_x + sin theta u_y,   omega = (-sin theta u_x + cos theta u_y) / b
///   wheels: right = (v + omega L / 2) / r,  left = (v - omega L / 2) / r
///
/// The map u -> wheels is linear, so scaling both wheels by one factor scales u by it: the
/// saturation below keeps the direction of motion of the feature point exactly.
#pragma once

#include <Eigen/Core>

namespace coop::ugv {

/// The robot's geometry and wheel limit (an on-board copy; defaults: K-Team Khepera III, the
/// values the simulator uses).
struct DriveParams {
  double wheel_radius_m = 0.021;
  double axle_length_m = 0.0885;               ///< distance between the wheel contact points
  double body_radius_m = 0.065;                ///< disc centred on the axle midpoint (laser origin)
  double feature_offset_m = 0.05;              ///< b > 0: feature point ahead of the axle midpoint
  double max_wheel_speed_rad_s = 0.5 / 0.021;  ///< 0.5 m/s at the rim
};

/// Throws std::invalid_argument("DriveParams.<field>: ...") for the first bad field.
void validate(const DriveParams& params);

/// Wheel speed commands, rad/s.
struct WheelSpeeds {
  double left_rad_s = 0.0;
  double right_rad_s = 0.0;
};

/// Result of the feedback linearization with saturation.
struct DriveCommand {
  WheelSpeeds wheels;
  double linear_m_s = 0.0;     ///< axle midpoint forward speed after saturation
  double angular_rad_s = 0.0;  ///< yaw rate after saturation
  double scale = 1.0;          ///< in (0, 1]: factor applied to both wheels (1 = not saturated)
  Eigen::Vector2d feature_velocity_m_s = Eigen::Vector2d::Zero();  ///< realized, W (= scale u)
};

/// Wheel speeds that move the feature point at world velocity `u_m_s` for heading
/// `heading_rad` (W), both scaled down together if one exceeds max_wheel_speed_rad_s.
DriveCommand feature_velocity_to_wheels(const DriveParams& params, double heading_rad,
                                        const Eigen::Vector2d& u_m_s);

/// World velocity of the feature point for given wheel speeds and heading (the forward map).
Eigen::Vector2d wheels_to_feature_velocity(const DriveParams& params, double heading_rad,
                                           const WheelSpeeds& wheels);

/// Wraps an angle to (-pi, pi].
double wrap_angle_rad(double angle_rad);

}  // namespace coop::ugv
