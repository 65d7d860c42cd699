/// @file
/// The UGV's on-board driver (issue 5, item 2): tracks the commanded world velocity v_G,i of its
/// feature point by feedback linearization (drive.hpp), adds its own obstacle-avoidance term
/// v_oa,i from its laser (obstacle_avoidance.hpp), dead-reckons its odometry from the wheel
/// encoders (odometry.hpp), and stops when its command or its encoders go stale.
///
/// World heading = initial heading (from the scenario) + odometry heading; the odometry frame is
/// the robot's start pose, so the world heading is all the driver needs of W. The closest laser
/// return of each scan is kept as a point of the odometry frame and re-measured from the current
/// odometry pose at every step, so v_oa is continuous between the 10 Hz scans.
///
/// The class is driven by plain structs and knows nothing of DDS, logging or the simulator: feed
/// samples as they arrive (set_command, set_encoders, set_scan) and call step(now) at the
/// control rate. Every input is validated; a refused sample is counted and never applied. Not
/// thread-safe. Parameters and measured behaviour: README.md beside this file.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "drive.hpp"
#include "obstacle_avoidance.hpp"
#include "odometry.hpp"
#include "ugv_types.hpp"

namespace coop::ugv {

/// Plausibility bounds: beyond them a sample is absurd (kOutOfRange).
struct DriverBounds {
  double max_command_speed_m_s = 10.0;
  double max_command_valid_for_s = 10.0;
  /// A command stamped more than this after the latest step's time is refused (it would stay
  /// fresh that long and, being the newest, shut out every honest command stamped before it).
  double max_command_lead_s = 1.0;
  std::size_t max_scan_rays = 360;  ///< idl kMaxLaserRays
};

struct DriverConfig {
  std::uint32_t robot_id = 0;
  double initial_heading_rad = 0.0;  ///< heading in W at start-up (the scenario's)
  DriveParams drive;
  OdometryParams odometry;
  OaParams oa;
  std::string oa_policy = kDefaultOaPolicy;
  double command_timeout_s = 0.2;  ///< used when the command's valid_for_s is 0
  double encoder_timeout_s = 0.1;  ///< 10 periods at 100 Hz
  double scan_timeout_s = 0.5;     ///< 5 periods at 10 Hz
  DriverBounds bounds;
};

/// Throws std::invalid_argument naming the first bad field ("DriverConfig.<field>: ...",
/// "DriveParams.<field>", "OdometryParams.<field>", "OaParams.<field>", or the unknown policy).
void validate(const DriverConfig& config);

/// What the driver is doing.
enum class DriverMode : std::uint8_t {
  kWaitingForEncoders,  ///< no encoder sample yet: wheels stopped
  kTracking,            ///< following a fresh command (plus v_oa)
  kStoppedNoCommand,    ///< no command received yet
  kStoppedStaleCommand,
  kStoppedStaleEncoders,  ///< heading unknown: stopped
};

/// Short description of a mode, for status lines.
const char* to_string(DriverMode mode);

/// One step's result (owned by the Driver, valid until the next step()).
struct DriverOutput {
  DriverMode mode = DriverMode::kWaitingForEncoders;
  bool command_fresh = false;
  bool encoders_fresh = false;
  bool scan_fresh = false;
  double heading_rad = 0.0;                               ///< W
  Eigen::Vector2d command_m_s = Eigen::Vector2d::Zero();  ///< v_G,i applied (0 when stopped), W
  OaResult oa;                                            ///< v_oa,i applied (0 when stopped), W
  /// Unknown (no fresh scan): negative. Nothing within range: range_max - robot radius.
  double min_clearance_m = -1.0;
  /// v_G,i + v_oa,i (0 when stopped), W: the ideal-kinematics actuation.
  Eigen::Vector2d feature_velocity_m_s = Eigen::Vector2d::Zero();
  DriveCommand drive;  ///< wheel speeds (saturated, direction kept) and what they realize
  /// A new odometry estimate was integrated since the previous step (publish it).
  bool odometry_new = false;
};

/// Counters of refused samples, per input (samples of other robots are not refusals).
struct RejectCounts {
  std::uint64_t command = 0;
  std::uint64_t encoders = 0;
  std::uint64_t scan = 0;
  std::uint64_t total() const { return command + encoders + scan; }
};

class Driver {
 public:
  /// Validates the configuration (std::invalid_argument naming the field).
  explicit Driver(const DriverConfig& config);

  InputResult set_command(const VelocityCommand& command);
  InputResult set_encoders(const EncoderSample& sample);
  InputResult set_scan(const ScanView& scan);

  /// Runs one control step at sim time `now_s`. No heap allocation.
  const DriverOutput& step(double now_s);

  const DriverConfig& config() const { return config_; }
  const DriverOutput& output() const { return output_; }
  const OdometryEstimate& odometry() const { return odometry_.estimate(); }
  const RejectCounts& rejected() const { return rejected_; }
  /// Fresh -> stale transitions of the command, the encoders and the scan, summed.
  std::uint64_t stale_events() const {
    return command_stale_.events + encoder_stale_.events + scan_stale_.events;
  }
  std::uint64_t command_stale_events() const { return command_stale_.events; }
  const OaPolicy& oa_policy() const { return *policy_; }

 private:
  struct Freshness {
    bool was_fresh = false;
    std::uint64_t events = 0;
    bool update(bool fresh) {
      if (was_fresh && !fresh) {
        ++events;
      }
      was_fresh = fresh;
      return fresh;
    }
  };

  DriverConfig config_;
  std::unique_ptr<OaPolicy> policy_;
  WheelOdometry odometry_;
  std::uint64_t odometry_published_ = 0;

  VelocityCommand command_;
  bool has_command_ = false;
  bool has_now_ = false;
  double now_s_ = 0.0;  ///< time of the latest step()
  Freshness command_stale_;
  Freshness encoder_stale_;
  Freshness scan_stale_;

  bool has_scan_ = false;
  double scan_stamp_s_ = 0.0;
  double scan_range_max_m_ = 0.0;
  bool obstacle_seen_ = false;
  Eigen::Vector2d obstacle_odom_m_ = Eigen::Vector2d::Zero();  ///< closest return, odometry frame

  RejectCounts rejected_;
  DriverOutput output_;
};

}  // namespace coop::ugv
