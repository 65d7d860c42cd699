/// @file
/// Everything a World is built from: physics rate, seed, mode, robots, obstacles, wind,
/// sensors and the stale-command policy. validate() refuses a bad configuration with
/// std::invalid_argument naming the field.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coop/sim/geometry.hpp"
#include "coop/sim/quadrotor.hpp"
#include "coop/sim/sensors.hpp"
#include "coop/sim/ugv.hpp"
#include "coop/sim/wind.hpp"

namespace coop::sim {

/// What the UAV does while its rotor command is missing or stale (dynamic mode). kHover and
/// kLand run a truth-fed stabilizer standing in for a flight controller's fail-safe; on the
/// ground both keep the rotors stopped.
enum class UavSafeMode : std::uint8_t {
  kHover,     ///< hold zero velocity (hover in place), as SYSTEM.md asks of a stale UAV
  kLand,      ///< descend at failsafe_descent_speed_m_s, then stop the rotors
  kHoldTrim,  ///< open loop: every rotor at the hover speed (drifts with any disturbance)
};

/// The UAV at start.
struct UavConfig {
  QuadrotorParams params;
  Eigen::Vector3d position_m = Eigen::Vector3d(0.0, 0.0, 1.5);  ///< p_A, W, z >= 0
  double yaw_rad = 0.0;                                         ///< level attitude Rz(yaw)
  bool start_at_hover_speed = true;  ///< rotors start at the hover speed, else at rest
};

/// One UGV at start (as in the scenario's UgvSpec).
struct UgvConfig {
  std::uint32_t id = 0;                                  ///< robot id, unique
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  ///< feature point, W
  double heading_rad = 0.0;
};

/// The whole world.
struct WorldConfig {
  double physics_hz = 1000.0;
  double gravity_m_s2 = 9.81;
  std::uint64_t seed = 1;  ///< every random stream derives from it (random.hpp)
  /// The paper's MATLAB setting: the UAV is a velocity-commanded point with level attitude and
  /// every UGV feature point a single integrator of its commanded velocity; rotor and wheel
  /// commands are refused, velocity commands accepted (and the reverse when false).
  bool ideal_kinematics = false;
  double command_timeout_s = 0.2;  ///< a command older than this is replaced by the safe default
  UavSafeMode uav_safe_mode = UavSafeMode::kHover;
  double failsafe_descent_speed_m_s = 0.5;  ///< for UavSafeMode::kLand
  UavConfig uav;
  UgvParams ugv_params;  ///< shared by all UGVs
  std::vector<UgvConfig> ugvs;
  std::vector<Circle> obstacles;  ///< vertical cylinders on the ground
  WindConfig wind;
  SensorsConfig sensors;
};

/// Throws std::invalid_argument("WorldConfig.<field>: <rule> (got <value>)") for the first bad
/// field: non-finite values, non-positive masses, inertias, radii, rates and time constants,
/// rates above physics_hz, probabilities outside [0, 1], a UAV that cannot lift its weight, a
/// camera rotation that is not a rotation, duplicate UGV ids, and UGVs or obstacles overlapping
/// each other at start.
void validate(const WorldConfig& config);

}  // namespace coop::sim
