/// @file
/// The UAV's on-board autopilot (issue 5, item 1): a cascaded Cartesian velocity controller
///
///   velocity command v_A (W) -> reference model -> velocity PI (W) + altimeter height hold
///   + horizontal position hold on the dead-reckoned position -> desired acceleration (W, tilt
///   and thrust limits) -> collective thrust + desired attitude
///   -> attitude P (quaternion error) -> body rates (rate limits) -> rate P -> torques (B)
///   -> X mixer with desaturation -> rotor speeds (FR, RL, FL, RR).
///
/// Frames (control.md 1): W world, z up; B body FLU; R_A = attitude body -> world; angular
/// velocity in B (gyro). The class is driven by plain structs and knows nothing of DDS, logging
/// or the simulator: feed the samples as they arrive (set_imu, set_velocity, set_altimeter,
/// set_command) and call step(now) at the control rate. Every input is validated (NaN or absurd
/// samples are refused, counted and never applied) and carries its sim-time stamp; an input older
/// than its timeout is stale. Not thread-safe. The parameters, gains and measured step responses
/// are in README.md beside this file.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "x_mixer.hpp"

namespace coop::uav {

/// Gains of the cascade. Units: velocity P 1/s, velocity I 1/s^2, height P 1/s, attitude P 1/s,
/// rate P 1/s (the rate loop's torque is inertia x gain x rate error).
struct AutopilotGains {
  Eigen::Vector3d velocity_p_1_s = Eigen::Vector3d(4.0, 4.0, 3.0);   ///< W axes
  Eigen::Vector3d velocity_i_1_s2 = Eigen::Vector3d(8.0, 8.0, 3.0);  ///< W axes
  /// Height hold from the altimeter: the height reference integrates the commanded vertical
  /// velocity and its error (clamped) adds height_p x error to the vertical velocity setpoint.
  /// 0 disables it.
  double height_p_1_s = 1.5;
  /// Horizontal position hold on the agent's own estimate: the position reference integrates
  /// the reference model's horizontal velocity, the estimate integrates the velocity sensor, and
  /// their difference (clamped) adds position_p x difference to the horizontal velocity setpoint.
  /// Through the velocity integral it also gets integral action, so a steady wind leaves no
  /// position offset. 0 disables it (a pure velocity loop).
  double position_p_1_s = 0.3;
  /// Natural frequency of the critically damped second-order reference model that shapes the
  /// velocity command (its acceleration is fed forward), rad/s. It turns a step into a smooth
  /// ramp the attitude loop can follow, so the PI loop does not wind up and overshoot.
  double reference_bandwidth_rad_s = 6.0;
  /// Lead of the acceleration feed-forward, s, W axes: the reference's jerk times this is added,
  /// which makes up for the lag of the horizontal acceleration (it needs a tilt, which arrives
  /// about this much after it is asked for); the vertical one only waits for the motors.
  Eigen::Vector3d feedforward_lead_s = Eigen::Vector3d(0.12, 0.12, 0.0);
  Eigen::Vector3d attitude_p_1_s = Eigen::Vector3d(7.0, 7.0, 3.0);  ///< roll, pitch, yaw (B)
  Eigen::Vector3d rate_p_1_s = Eigen::Vector3d(20.0, 20.0, 10.0);   ///< roll, pitch, yaw (B)
  /// Feed the airframe's linear drag at the reference velocity forward (still air assumed).
  bool drag_feedforward = true;
};

/// Saturations. Commands beyond a limit are clamped (and flagged), never refused.
struct AutopilotLimits {
  double max_tilt_rad = 0.5235987755982988;  ///< 30 deg between z_B and z_W
  double max_horizontal_speed_m_s = 2.0;     ///< command clamp (norm of the x, y part)
  double max_vertical_speed_m_s = 1.0;       ///< command clamp
  double max_yaw_rate_rad_s = 1.0;           ///< command clamp
  /// Largest acceleration of the reference model, m/s^2 (horizontal norm and vertical each).
  double max_reference_acceleration_m_s2 = 4.0;
  /// Collective thrust range as fractions of the rotors' total thrust at max speed. The upper
  /// bound leaves headroom for attitude torques.
  double min_thrust_fraction = 0.05;
  double max_thrust_fraction = 0.85;
  /// Least vertical acceleration (incl. gravity) asked for, as a fraction of g: the autopilot
  /// never commands free fall.
  double min_vertical_acceleration_fraction = 0.3;
  Eigen::Vector3d max_rate_rad_s = Eigen::Vector3d(3.5, 3.5, 2.0);  ///< body rate command clamp
  double max_velocity_integral_m_s2 = 3.0;  ///< |each integral term| (anti-windup)
  double max_height_error_m = 0.3;          ///< height reference kept this close (anti-windup)
  /// Horizontal position reference kept this close to the estimate (anti-windup), m.
  double max_position_error_m = 0.3;
  double max_yaw_error_rad = 0.5;  ///< yaw reference kept this close (anti-windup)
};

/// Staleness. An input older than its timeout (sim time) is stale.
struct AutopilotTimeouts {
  double command_s = 0.2;  ///< used when the command's own valid_for_s is 0
  double imu_s = 0.05;
  double velocity_s = 0.1;
  double altimeter_s = 0.2;
};

/// Plausibility bounds: a sample beyond them is absurd and refused (kOutOfRange).
struct InputBounds {
  double max_command_speed_m_s = 20.0;
  double max_command_yaw_rate_rad_s = 10.0;
  double max_command_valid_for_s = 10.0;
  /// A command stamped more than this after the latest step's time is refused: it would stay
  /// fresh that long and, being the newest, shut out every honest command stamped before it.
  double max_command_lead_s = 1.0;
  double max_speed_m_s = 50.0;             ///< velocity sensor
  double max_angular_rate_rad_s = 35;      ///< gyro (2000 deg/s)
  double max_quaternion_norm_error = 0.1;  ///< | |q| - 1 |
  double max_height_m = 500.0;             ///< altimeter (and >= 0)
};

/// Everything the autopilot is built from. validate() refuses a bad one.
struct AutopilotConfig {
  AirframeParams airframe;
  AutopilotGains gains;
  AutopilotLimits limits;
  AutopilotTimeouts timeouts;
  InputBounds bounds;
};

/// Throws std::invalid_argument("AutopilotConfig.<field>: <rule> (got <value>)") for the first
/// bad field.
void validate(const AutopilotConfig& config);

/// IMU sample (coop::Imu): attitude estimate and gyro.
struct ImuSample {
  double stamp_s = 0.0;                                              ///< sim time
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();      ///< R_A, B -> W
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< omega_A, B
};

/// Velocity sensor sample (coop::VelocitySensor), W axes.
struct VelocitySample {
  double stamp_s = 0.0;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
};

/// Altimeter sample (coop::Altimeter): body origin above the ground.
struct AltimeterSample {
  double stamp_s = 0.0;
  double height_m = 0.0;
};

/// Velocity command (coop::UavVelocityCommand): v_A in W and a yaw rate.
struct VelocityCommand {
  double stamp_s = 0.0;                                    ///< header.sim_time_s
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  ///< v_A, W
  double yaw_rate_rad_s = 0.0;                             ///< about z_W
  double valid_for_s = 0.0;  ///< stale this long after stamp_s; 0 = AutopilotTimeouts::command_s
};

/// What happened to an input sample.
enum class InputResult : std::uint8_t {
  kAccepted,
  kNonFinite,   ///< NaN or infinite field
  kOutOfRange,  ///< absurd value (InputBounds) or malformed (e.g. quaternion far from unit)
  kOutOfOrder,  ///< stamped before the latest accepted sample of the same input
};

/// Short name of an InputResult, for logs.
const char* to_string(InputResult result);

/// Validates and keeps the latest velocity command; decides freshness. Used by the Autopilot
/// and, alone, by the ideal-kinematics forwarder.
class CommandGate {
 public:
  CommandGate(const AutopilotLimits& limits, const AutopilotTimeouts& timeouts,
              const InputBounds& bounds);

  /// Validates and stores a command (the latest stamp wins). Once update() has run, a stamp
  /// more than InputBounds::max_command_lead_s past its time is out of range.
  InputResult set(const VelocityCommand& command);
  /// True while the latest accepted command is not older than its validity at `now_s`.
  bool fresh(double now_s) const;
  /// Updates the fresh -> stale bookkeeping; returns fresh(now_s). Call once per step.
  bool update(double now_s);
  /// The latest accepted command (meaningful once has_command()).
  const VelocityCommand& latest() const { return command_; }
  bool has_command() const { return has_command_; }
  /// The command clamped to the speed and yaw-rate limits.
  Eigen::Vector3d clamped_velocity_m_s() const;
  double clamped_yaw_rate_rad_s() const;
  /// Times a fresh command went stale.
  std::uint64_t stale_events() const { return stale_events_; }

 private:
  AutopilotLimits limits_;
  AutopilotTimeouts timeouts_;
  InputBounds bounds_;
  VelocityCommand command_;
  bool has_command_ = false;
  bool was_fresh_ = false;
  bool has_now_ = false;
  double now_s_ = 0.0;  ///< time of the latest update()
  std::uint64_t stale_events_ = 0;
};

/// What the autopilot is doing.
enum class AutopilotMode : std::uint8_t {
  kWaitingForSensors,  ///< no IMU or velocity sample yet: no output
  kTracking,           ///< following a fresh velocity command
  kHoverNoCommand,     ///< no command received yet: v target 0
  kHoverStaleCommand,  ///< the command went stale: v target 0
  kHoldNoVelocity,     ///< velocity sensor stale: attitude level + integral terms held
  kOpenLoopNoImu,      ///< IMU stale: equal rotor speeds at the hover thrust, no feedback
};

/// Short description of a mode, for status lines.
const char* to_string(AutopilotMode mode);

/// One control step's result (owned by the Autopilot, valid until the next step()).
struct AutopilotOutput {
  bool valid = false;  ///< false while kWaitingForSensors: publish nothing
  AutopilotMode mode = AutopilotMode::kWaitingForSensors;
  RotorSpeeds rotor_speed_rad_s{};  ///< FR, RL, FL, RR
  bool command_fresh = false;
  bool imu_fresh = false;
  bool velocity_fresh = false;
  bool altimeter_fresh = false;
  Eigen::Vector3d velocity_target_m_s = Eigen::Vector3d::Zero();     ///< clamped command or 0, W
  Eigen::Vector3d reference_velocity_m_s = Eigen::Vector3d::Zero();  ///< reference model, W
  Eigen::Vector3d reference_accel_m_s2 = Eigen::Vector3d::Zero();    ///< its derivative, W
  Eigen::Vector3d velocity_setpoint_m_s = Eigen::Vector3d::Zero();   ///< incl. holds, W
  /// Horizontal position reference minus the dead-reckoned estimate (clamped), W x, y, m.
  Eigen::Vector2d position_error_m = Eigen::Vector2d::Zero();
  Eigen::Vector3d acceleration_m_s2 = Eigen::Vector3d::Zero();  ///< desired, incl. gravity, W
  /// The integral terms (wind and trim estimate), W, m/s^2.
  Eigen::Vector3d integral_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude_setpoint = Eigen::Quaterniond::Identity();  ///< B_d -> W
  double thrust_n = 0.0;                                                  ///< collective, along z_B
  Eigen::Vector3d rate_setpoint_rad_s = Eigen::Vector3d::Zero();          ///< B
  Eigen::Vector3d torque_n_m = Eigen::Vector3d::Zero();                   ///< wanted, B
  double tilt_setpoint_rad = 0.0;
  bool tilt_limited = false;    ///< the horizontal acceleration was cut by the tilt limit
  bool thrust_limited = false;  ///< the collective thrust was clamped
  bool rate_limited = false;    ///< a body-rate command was clamped
  MixerResult mixer;            ///< desaturation applied by the mixer
};

/// Counters of refused samples, per input.
struct RejectCounts {
  std::uint64_t imu = 0;
  std::uint64_t velocity = 0;
  std::uint64_t altimeter = 0;
  std::uint64_t command = 0;
  std::uint64_t total() const { return imu + velocity + altimeter + command; }
};

/// The autopilot.
class Autopilot {
 public:
  /// Validates the configuration (std::invalid_argument naming the field).
  explicit Autopilot(const AutopilotConfig& config);

  InputResult set_imu(const ImuSample& sample);
  InputResult set_velocity(const VelocitySample& sample);
  InputResult set_altimeter(const AltimeterSample& sample);
  InputResult set_command(const VelocityCommand& command);

  /// Runs one control step at sim time `now_s` (non-decreasing). The integration step is the
  /// time since the previous call, capped at 50 ms. No heap allocation.
  const AutopilotOutput& step(double now_s);

  const AutopilotConfig& config() const { return config_; }
  const AutopilotOutput& output() const { return output_; }
  const RejectCounts& rejected() const { return rejected_; }
  /// Fresh -> stale transitions of the command and the sensors, summed.
  std::uint64_t stale_events() const;
  std::uint64_t command_stale_events() const { return gate_.stale_events(); }

 private:
  struct Freshness {
    bool was_fresh = false;
    std::uint64_t stale_events = 0;
    bool update(bool fresh) {
      if (was_fresh && !fresh) {
        ++stale_events;
      }
      was_fresh = fresh;
      return fresh;
    }
  };

  void attitude_and_rates(const Eigen::Matrix3d& R, double yaw_rate_ff_rad_s);

  AutopilotConfig config_;
  XMixer mixer_;
  CommandGate gate_;
  double max_thrust_n_;
  double min_thrust_n_;

  ImuSample imu_;
  VelocitySample velocity_;
  AltimeterSample altimeter_;
  bool has_imu_ = false;
  bool has_velocity_ = false;
  bool has_altimeter_ = false;
  Freshness imu_fresh_;
  Freshness velocity_fresh_;
  Freshness altimeter_fresh_;

  bool initialized_ = false;  ///< reference states set from the first full sensor set
  bool height_ref_valid_ = false;
  bool position_ref_valid_ = false;
  // Horizontal position reference (integral of the reference velocity) minus the estimate
  // (integral of the velocity sensor, each sample held until the next), W x, y.
  Eigen::Vector2d position_error_m_ = Eigen::Vector2d::Zero();
  double last_step_s_ = 0.0;
  Eigen::Vector3d reference_velocity_m_s_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d reference_accel_m_s2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d integral_m_s2_ = Eigen::Vector3d::Zero();
  // Height reference = offset + integral of the reference vertical velocity; the offset is the
  // mean of the first kHeightInitSamples altimeter samples (minus that integral), so one noisy
  // sample does not set it.
  double reference_climb_m_ = 0.0;
  double height_offset_m_ = 0.0;
  int height_samples_ = 0;
  double height_stamp_s_ = 0.0;
  double yaw_ref_rad_ = 0.0;
  // Velocity samples averaged into the reference velocity at start-up, and the latest one's stamp.
  int start_velocity_samples_ = 0;
  double start_velocity_stamp_s_ = 0.0;

  RejectCounts rejected_;
  AutopilotOutput output_;
};

/// Yaw of an attitude (rotation about z_W of the body x axis), rad in (-pi, pi].
double yaw_of(const Eigen::Quaterniond& attitude);
/// Wraps an angle to (-pi, pi].
double wrap_angle_rad(double angle_rad);

}  // namespace coop::uav
