/// @file
/// Quadrotor rigid-body model: 6 DOF, world W z up, body B FLU, attitude as the quaternion
/// body -> world, four rotors with first-order motor dynamics, thrust k_f w^2 and drag torque
/// k_m w^2, linear aerodynamic drag on the air-relative velocity, and a flat-ground contact.
///
/// Rotor layout: X configuration, in the order of idl/commands.idl (the PX4 "quad X" order):
///   0 front-right (CCW seen from above), 1 rear-left (CCW), 2 front-left (CW), 3 rear-right (CW),
/// each at arm_length_m from the centre on the body diagonals. A CCW rotor puts a reaction torque
/// of -k_m w^2 on the body about z_B, a CW rotor +k_m w^2. The + configuration is not offered:
/// the IDL's rotor order names the X positions.
///
/// Integration (step()): classic RK4 on (p, v, q, omega) with the rotor speeds evaluated exactly
/// at every stage from the closed-form first-order motor response, the wind held over the step,
/// the quaternion renormalized after the step, then the ground constraint.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coop::sim {

/// Rotor speeds, rad/s, order FR, RL, FL, RR.
using RotorSpeeds = std::array<double, 4>;

/// Physical parameters. Defaults: AscTec Pelican as modelled by RotorS
/// (ethz-asl/rotors_simulator, rotors_description/urdf/pelican.xacro), except where noted.
struct QuadrotorParams {
  double mass_kg = 1.0;  ///< RotorS pelican
  /// Diagonal inertia in B, kg m^2 (RotorS pelican body inertia).
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d(0.01, 0.01, 0.02);
  double arm_length_m = 0.21;  ///< centre to rotor axis (RotorS pelican)
  /// k_f: rotor thrust = k_f w^2, N/(rad/s)^2 (RotorS motor_constant).
  double thrust_coefficient_n_s2 = 9.9865e-6;
  /// k_m: rotor drag torque = k_m w^2, N m/(rad/s)^2 (RotorS moment_constant 0.016 m times k_f).
  double torque_coefficient_n_m_s2 = 0.016 * 9.9865e-6;
  double motor_time_constant_up_s = 0.0125;   ///< first-order lag when speeding up (RotorS)
  double motor_time_constant_down_s = 0.025;  ///< ... when slowing down (RotorS)
  double max_rotor_speed_rad_s = 838.0;       ///< commands are clamped to [0, max] (RotorS)
  /// Linear drag, B axes, N/(m/s): force = -R diag(d) R^T (v - wind). x, y: RotorS rotor drag
  /// 8.06428e-5 N s/rad/m times the hover speed times 4 rotors; z: assumption.
  Eigen::Vector3d linear_drag_n_s_m = Eigen::Vector3d(0.16, 0.16, 0.10);
  /// Rotational damping, B axes, N m/(rad/s): torque = -diag(d) omega. Default none.
  Eigen::Vector3d angular_drag_n_m_s = Eigen::Vector3d::Zero();
};

/// Full state.
struct QuadrotorState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();              ///< p_A, W
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();            ///< W
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();      ///< R_A, B -> W
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< omega_A, B
  RotorSpeeds rotor_speed_rad_s{};                                   ///< actual motor speeds
  bool on_ground = false;  ///< resting on z = 0 (held level, v = omega = 0)
};

/// Collective thrust along z_B (N) and torque in B (N m).
struct RotorWrench {
  double thrust_n = 0.0;
  Eigen::Vector3d torque_n_m = Eigen::Vector3d::Zero();
};

/// Rotor speed at which the four rotors together carry the weight: sqrt(m g / (4 k_f)), rad/s.
double hover_rotor_speed_rad_s(const QuadrotorParams& params, double gravity_m_s2);

/// Rotor i's hub position in B, m (X configuration, order FR, RL, FL, RR).
Eigen::Vector3d rotor_position_body_m(const QuadrotorParams& params, int rotor);

/// +1 for the counter-clockwise rotors (0 FR, 1 RL), -1 for the clockwise ones (2 FL, 3 RR).
double rotor_spin_direction(int rotor);

/// Thrust and torque of the rotors at the given speeds.
RotorWrench rotor_wrench(const QuadrotorParams& params, const RotorSpeeds& speed_rad_s);

/// The quadrotor dynamics over one parameter set.
class QuadrotorModel {
 public:
  QuadrotorModel(const QuadrotorParams& params, double gravity_m_s2);

  /// Advances `state` by dt_s with the commanded rotor speeds (clamped to [0, max]) and the wind
  /// velocity (W, m/s) held over the step. See the file comment for the scheme.
  void step(QuadrotorState& state, const RotorSpeeds& command_rad_s,
            const Eigen::Vector3d& wind_m_s, double dt_s) const;

  /// Rotor speeds producing the wanted thrust (N) and torque (B, N m): the inverse mixer, with
  /// each w^2 clamped to [0, max^2].
  RotorSpeeds mix(double thrust_n, const Eigen::Vector3d& torque_n_m) const;

  /// A truth-fed stabilizer used as the simulator's fail-safe when the rotor command is stale:
  /// tracks the world velocity `target_velocity_m_s` with a level-ish attitude (tilt <= 20 deg)
  /// and the current yaw. Returns rotor speed commands.
  RotorSpeeds stabilize(const QuadrotorState& state,
                        const Eigen::Vector3d& target_velocity_m_s) const;

  const QuadrotorParams& params() const { return params_; }
  double gravity_m_s2() const { return gravity_m_s2_; }
  /// hover_rotor_speed_rad_s() of these parameters, rad/s.
  double hover_speed_rad_s() const { return hover_speed_rad_s_; }

 private:
  using Vector13d = Eigen::Matrix<double, 13, 1>;
  Vector13d derivative(const Vector13d& x, const RotorSpeeds& speed_rad_s,
                       const Eigen::Vector3d& wind_m_s) const;

  QuadrotorParams params_;
  double gravity_m_s2_;
  double hover_speed_rad_s_;
  Eigen::Vector3d inverse_inertia_;
  Eigen::Matrix4d mixer_;          ///< (T, tau) = mixer_ * w^2
  Eigen::Matrix4d inverse_mixer_;  ///< w^2 = inverse_mixer_ * (T, tau)
};

}  // namespace coop::sim
