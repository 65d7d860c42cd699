/// @file
/// Differential-drive UGV (unicycle) kinematics. The body is a disc centred on the axle
/// midpoint; the feature point (control.md 1.4) is the feedback-linearized point at distance b
/// ahead of the axle: x_i = axle + b (cos theta, sin theta).
///
/// Integration (step_unicycle()): each wheel speed moves toward its clamped command by at most
/// max_wheel_accel dt, and the pose follows the exact arc of the mean (start + end) / 2 wheel
/// speeds over the step. For constant wheel speeds this is the closed-form arc, to round-off.
#pragma once

#include <Eigen/Core>

namespace coop::sim {

/// Parameters, shared by every UGV. Defaults: K-Team Khepera III (wheel radius 21 mm, axle
/// 88.5 mm, body radius 65 mm as in control.md 13, top speed 0.5 m/s); the acceleration limit and
/// b are assumptions.
struct UgvParams {
  double wheel_radius_m = 0.021;
  double axle_length_m = 0.0885;   ///< distance between the wheel contact points
  double body_radius_m = 0.065;    ///< collision and laser-target disc, centred on the axle
  double feature_offset_m = 0.05;  ///< b, > 0
  double max_wheel_speed_rad_s = 0.5 / 0.021;   ///< 0.5 m/s at the rim
  double max_wheel_accel_rad_s2 = 1.0 / 0.021;  ///< 1 m/s^2 at the rim (assumption)
};

/// State of one UGV.
struct UgvState {
  Eigen::Vector2d axle_position_m = Eigen::Vector2d::Zero();  ///< W
  double heading_rad = 0.0;                                   ///< in (-pi, pi]
  double left_wheel_rad_s = 0.0;                              ///< actual wheel speeds
  double right_wheel_rad_s = 0.0;
  double left_angle_rad = 0.0;  ///< accumulated wheel angles
  double right_angle_rad = 0.0;
  double linear_speed_m_s = 0.0;     ///< forward speed of the axle midpoint over the last step
  double angular_speed_rad_s = 0.0;  ///< yaw rate over the last step
};

/// Feature point x_i = axle + b (cos theta, sin theta), W, m.
Eigen::Vector2d feature_point_m(const UgvParams& params, const UgvState& state);

/// Axle midpoint of a robot whose feature point is at `feature_m` with heading `heading_rad`.
Eigen::Vector2d axle_from_feature_m(const UgvParams& params, const Eigen::Vector2d& feature_m,
                                    double heading_rad);

/// Wraps an angle to (-pi, pi].
double wrap_angle_rad(double angle_rad);

/// One step of the unicycle with wheel-speed and wheel-acceleration limits (no contacts).
void step_unicycle(const UgvParams& params, UgvState& state, double left_command_rad_s,
                   double right_command_rad_s, double dt_s);

/// One step of the ideal-kinematics UGV: the feature point moves exactly as the single
/// integrator dx/dt = u (u held over the step, no limits), the heading follows the
/// feedback-linearized unicycle d(theta)/dt = (-sin theta u_x + cos theta u_y) / b in closed
/// form, and the wheel speeds and angles are those that realize the motion.
void step_feature_integrator(const UgvParams& params, UgvState& state,
                             const Eigen::Vector2d& feature_velocity_m_s, double dt_s);

}  // namespace coop::sim
