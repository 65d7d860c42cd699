/// @file
/// The world simulator: one quadrotor UAV, N differential-drive UGVs, cylindrical obstacles on
/// flat ground, wind, and the sensor models, advanced in fixed steps. It knows nothing of DDS:
/// the coop_sim process feeds the set_*_command() methods from the command topics, calls
/// step() at the physics rate (paced or lockstep) and publishes what the returned StepOutput
/// marks fresh.
///
/// Determinism: the state after k steps is a pure function of the configuration (seed
/// included) and of the sequence of (step index, accepted command) pairs; two runs that feed
/// the same commands between the same steps are bit-identical.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coop/sim/messages.hpp"
#include "coop/sim/quadrotor.hpp"
#include "coop/sim/sensors.hpp"
#include "coop/sim/ugv.hpp"
#include "coop/sim/wind.hpp"
#include "coop/sim/world_config.hpp"

namespace coop::sim {

/// Rotor speed command (coop::RotorSpeedCommand), dynamic mode only.
struct RotorCommand {
  double stamp_s = 0.0;             ///< header.sim_time_s
  RotorSpeeds rotor_speed_rad_s{};  ///< FR, RL, FL, RR
};

/// Wheel speed command (coop::WheelSpeedCommand), dynamic mode only.
struct WheelCommand {
  std::uint32_t robot_id = 0;
  double stamp_s = 0.0;
  double left_rad_s = 0.0;
  double right_rad_s = 0.0;
};

/// UAV velocity command (coop::UavVelocityCommand), ideal-kinematics mode only.
struct UavVelocityCommand {
  double stamp_s = 0.0;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  ///< v_A, W
  double yaw_rate_rad_s = 0.0;
  double valid_for_s = 0.0;  ///< > 0 overrides WorldConfig::command_timeout_s
};

/// UGV feature-point velocity command, ideal-kinematics mode only: the velocity the feature
/// point realizes, i.e. v_G,i plus the UGV's own obstacle-avoidance term v_oa,i.
struct UgvVelocityCommand {
  std::uint32_t robot_id = 0;
  double stamp_s = 0.0;
  Eigen::Vector2d velocity_m_s = Eigen::Vector2d::Zero();  ///< W
  double valid_for_s = 0.0;  ///< > 0 overrides WorldConfig::command_timeout_s
};

/// A sample slot: `fresh` is true on the steps at which the sensor produced `sample`.
template <typename T>
struct Emitted {
  bool fresh = false;
  T sample;
};

/// Per-UGV outputs of one step (configuration order).
struct UgvOutput {
  Emitted<WheelEncoders> encoders;
  Emitted<LaserScan> scan;
};

/// Everything step() produced. Owned by the World and reused: valid until the next step().
struct StepOutput {
  std::uint64_t step = 0;   ///< steps completed (SimClock.step)
  double sim_time_s = 0.0;  ///< time after the step
  Emitted<Imu> imu;
  Emitted<Altimeter> altimeter;
  Emitted<VelocitySensor> velocity;
  Emitted<CameraFeatures> camera;
  Emitted<GroundTruth> ground_truth;
  std::vector<UgvOutput> ugvs;
};

/// Counters for the simulator's status.
struct SimStats {
  std::uint64_t steps = 0;
  std::uint64_t uav_stale_events = 0;    ///< the UAV command went from fresh to stale
  std::uint64_t ugv_stale_events = 0;    ///< a UGV command went from fresh to stale (all UGVs)
  std::uint64_t uav_safe_steps = 0;      ///< steps run on the UAV safe default
  std::uint64_t ugv_safe_steps = 0;      ///< UGV-steps run on the stop default (all UGVs)
  std::uint64_t rejected_commands = 0;   ///< non-finite, unknown robot id, or wrong mode
  std::uint64_t contacts = 0;            ///< times a UGV went from free to in contact
  bool uav_command_fresh = false;        ///< at the last step
  std::uint32_t ugv_commands_fresh = 0;  ///< UGVs with a fresh command at the last step
};

/// The simulated world.
class World {
 public:
  /// Validates the configuration (throws std::invalid_argument naming the field) and builds
  /// the initial state: UGVs at rest, the UAV level at its start pose.
  explicit World(const WorldConfig& config);

  /// Advances one physics step: applies the latest commands (or the safe defaults for stale
  /// ones), integrates, resolves contacts, and samples the sensors that are due at the new
  /// time. No heap allocation after the first few steps.
  const StepOutput& step();

  /// Latest rotor command. Refused (false, counted) in ideal mode or if non-finite.
  bool set_rotor_command(const RotorCommand& command);
  /// Latest wheel command of one UGV. Refused in ideal mode, for an unknown id, or non-finite.
  bool set_wheel_command(const WheelCommand& command);
  /// Latest UAV velocity command. Refused unless in ideal mode, or if non-finite.
  bool set_uav_velocity_command(const UavVelocityCommand& command);
  /// Latest UGV feature-point velocity command. Refused unless in ideal mode, for an unknown
  /// id, or if non-finite.
  bool set_ugv_velocity_command(const UgvVelocityCommand& command);

  /// Simulation time, steps / physics_hz (no accumulated round-off).
  double sim_time_s() const { return static_cast<double>(steps_) / config_.physics_hz; }
  /// Physics steps completed.
  std::uint64_t steps() const { return steps_; }
  /// Physics step, 1 / physics_hz, s.
  double step_s() const { return step_s_; }
  /// The validated configuration.
  const WorldConfig& config() const { return config_; }
  /// Stale-command, rejection and contact counters.
  const SimStats& stats() const { return stats_; }
  /// The quadrotor model (hover speed, mixer, fail-safe stabilizer).
  const QuadrotorModel& uav_model() const { return uav_model_; }
  /// True UAV state.
  const QuadrotorState& uav_state() const { return uav_; }
  /// True UGV states, configuration order.
  const std::vector<UgvState>& ugv_states() const { return ugvs_; }
  /// Feature point of UGV `index` (configuration order), W, m.
  Eigen::Vector2d ugv_feature_m(std::size_t index) const;
  /// Whether UGV `index` touched an obstacle or another UGV at the last step.
  bool ugv_in_contact(std::size_t index) const { return in_contact_[index] != 0; }
  /// Index (configuration order) of a robot id.
  std::optional<std::size_t> ugv_index(std::uint32_t robot_id) const;
  /// Wind velocity held over the next step, W, m/s.
  const Eigen::Vector3d& wind_m_s() const { return wind_.velocity_m_s(); }

  /// Writes the ground truth of the current state into `out` (reusing its storage).
  void fill_ground_truth(GroundTruth& out) const;

  /// Overwrites the UAV state (tests, scenario resets). The attitude is renormalized.
  void set_uav_state(const QuadrotorState& state);
  /// Overwrites UGV `index`'s state (tests, scenario resets). No contact check.
  void set_ugv_state(std::size_t index, const UgvState& state);

 private:
  struct CommandClock {
    double stamp_s = -std::numeric_limits<double>::infinity();
    double valid_for_s = 0.0;
    bool received = false;
    bool was_fresh = false;
  };

  void step_uav(double now_s);
  void step_ugvs(double now_s);
  void resolve_contacts(std::size_t i, double max_displacement_m);
  void detect_contacts(double max_displacement_m);
  void sort_by_x();
  template <typename F>
  void for_each_neighbour(std::size_t i, double bound_m, F&& f) const;
  void emit_sensors();

  WorldConfig config_;
  double step_s_;
  std::uint64_t steps_ = 0;
  SimStats stats_;

  QuadrotorModel uav_model_;
  QuadrotorState uav_;
  double ideal_yaw_rad_ = 0.0;
  Eigen::Vector3d uav_acceleration_m_s2_ = Eigen::Vector3d::Zero();
  WindModel wind_;

  std::vector<UgvState> ugvs_;
  std::vector<std::pair<std::uint32_t, std::size_t>> id_to_index_;  ///< sorted by id

  RotorCommand rotor_command_;
  UavVelocityCommand uav_velocity_command_;
  CommandClock uav_clock_;
  std::vector<WheelCommand> wheel_commands_;
  std::vector<UgvVelocityCommand> ugv_velocity_commands_;
  std::vector<CommandClock> ugv_clocks_;

  // Contact resolution scratch, sized once.
  std::vector<Eigen::Vector2d> start_axle_m_;
  std::vector<Eigen::Vector2d> free_axle_m_;
  std::vector<std::size_t> order_;  ///< UGV indices sorted by axle x
  std::vector<double> order_x_m_;   ///< axle x of order_[k] when sorted
  std::vector<std::size_t> rank_;   ///< position of each UGV in order_
  std::vector<char> in_contact_;
  std::vector<char> was_in_contact_;

  // Sensors.
  SampleClock imu_clock_;
  SampleClock altimeter_clock_;
  SampleClock velocity_clock_;
  SampleClock camera_clock_;
  SampleClock encoder_clock_;
  SampleClock laser_clock_;
  SampleClock ground_truth_clock_;
  ImuModel imu_;
  RandomStream altimeter_rng_;
  RandomStream velocity_rng_;
  CameraModel camera_;
  std::vector<EncoderModel> encoders_;
  std::vector<LaserModel> lasers_;
  std::vector<Eigen::Vector2d> features_m_;
  std::vector<Circle> laser_candidates_;

  StepOutput output_;
};

}  // namespace coop::sim
