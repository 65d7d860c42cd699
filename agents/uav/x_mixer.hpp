/// @file
/// The airframe the autopilot assumes, and the X-configuration rotor mixer with desaturation.
///
/// Rotor layout (idl/commands.idl order, PX4 "quad X"): 0 front-right (CCW seen from above),
/// 1 rear-left (CCW), 2 front-left (CW), 3 rear-right (CW), each at arm_length_m on the body
/// diagonals. Rotor i gives thrust k_f w_i^2 along z_B and a reaction torque -s_i k_m w_i^2 about
/// z_B (s_i = +1 for CCW, -1 for CW). So
///   T     = k_f sum w_i^2
///   tau_x = k_f sum y_i w_i^2,   tau_y = -k_f sum x_i w_i^2,   tau_z = -k_m sum s_i w_i^2.
#pragma once

#include <array>

#include <Eigen/Core>

namespace coop::uav {

/// Rotor speeds, rad/s, order FR, RL, FL, RR.
using RotorSpeeds = std::array<double, 4>;

/// The autopilot's model of the airframe (an on-board copy: nothing is read from a simulator).
/// Defaults: AscTec Pelican as modelled by RotorS, the values the simulator uses.
struct AirframeParams {
  double mass_kg = 1.0;
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d(0.01, 0.01, 0.02);  ///< diagonal, B
  double arm_length_m = 0.21;                                         ///< centre to rotor axis
  double thrust_coefficient_n_s2 = 9.9865e-6;                         ///< k_f, N/(rad/s)^2
  double torque_coefficient_n_m_s2 = 0.016 * 9.9865e-6;               ///< k_m, N m/(rad/s)^2
  double max_rotor_speed_rad_s = 838.0;
  double min_rotor_speed_rad_s = 0.0;  ///< idle speed while armed
  /// Linear drag, B axes, N/(m/s), for the drag feed-forward (force = -R diag(d) R^T v_air).
  Eigen::Vector3d linear_drag_n_s_m = Eigen::Vector3d(0.16, 0.16, 0.10);
  double gravity_m_s2 = 9.81;
};

/// How the mixer had to bend the wanted wrench to fit the rotor limits.
struct MixerResult {
  bool saturated = false;         ///< anything below was changed
  double roll_pitch_scale = 1.0;  ///< factor applied to (tau_x, tau_y)
  double yaw_scale = 1.0;         ///< factor applied to tau_z
  double thrust_shift_n = 0.0;    ///< change of the collective thrust to keep roll/pitch
};

/// X mixer: wrench (T, tau) -> rotor speeds, inside [min, max] rotor speed. Priorities when the
/// wanted wrench does not fit: roll/pitch torque first (the collective thrust is shifted to make
/// room, and only if the torque alone exceeds the span is it scaled down), then the thrust, then
/// the yaw torque (scaled down to what is left).
class XMixer {
 public:
  explicit XMixer(const AirframeParams& params);

  /// Rotor speeds for thrust (N, along z_B) and torque (N m, B). No heap allocation.
  RotorSpeeds mix(double thrust_n, const Eigen::Vector3d& torque_n_m, MixerResult* result) const;

  /// Thrust and torque produced by the given rotor speeds (the forward model).
  void wrench(const RotorSpeeds& speed_rad_s, double* thrust_n, Eigen::Vector3d* torque_n_m) const;

  /// Total thrust of the four rotors at max speed, N.
  double max_total_thrust_n() const;
  /// Rotor speed at which the four rotors carry the weight, rad/s.
  double hover_speed_rad_s() const;

 private:
  AirframeParams params_;
  Eigen::Matrix4d mixer_;          ///< (T, tau) = mixer_ w^2
  Eigen::Matrix4d inverse_mixer_;  ///< w^2 = inverse_mixer_ (T, tau)
};

}  // namespace coop::uav
