/// @file
/// Relative localization of N UGVs from anonymous camera points (issue 5, item 3). The
/// algorithm, its parameters and its measured accuracy are in README.md beside this file.
///
/// Frames (control.md 1): W = world (z up; its yaw is the IMU's), B = UAV body (FLU),
/// C = camera (optical), R_BC maps camera axes to body axes. Every UGV reports odometry in its
/// own odometry frame O_i (its start-up pose), related to W by an unknown rotation phi_i and
/// translation; the localizer estimates phi_i, never the translation (it is not needed).
///
/// The class is driven by plain structs and knows nothing of DDS or logging: feed the sensor
/// samples as they arrive (on_odometry, on_attitude, on_altitude, on_velocity) and call
/// on_camera for each frame; it returns the estimates for that frame. A frame at time t uses
/// only samples stamped at or before t (so a lockstep run is deterministic). Not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry.hpp"

namespace coop::localizer {

/// Track status, as in coop::TrackStatus (idl/estimation.idl).
enum class TrackStatus {
  kTentative,  ///< a point is hypothesised to be this UGV; identity not confirmed yet
  kTracking,   ///< identity confirmed, updated by a camera point in this frame
  kCoasting,   ///< identity confirmed, predicted only (miss, occlusion, out of view)
  kLost        ///< not trusted: never seen, or not updated for lost_after_s
};

/// Why an input was refused (kAccepted if it was applied).
enum class InputResult {
  kAccepted,
  kNonFinite,   ///< NaN or Inf in a field
  kOutOfRange,  ///< absurd value (negative height, non-unit quaternion, bad intrinsics, ...)
  kUnknownId,   ///< odometry of a robot not in LocalizerConfig::ugv_ids
  kOutOfOrder,  ///< not newer than the previous sample of the same stream
  kWrongSize    ///< more image points than LocalizerConfig::max_image_points
};

/// Short name of an InputResult ("accepted", "non-finite", ...).
const char* to_string(InputResult result);

/// Parameters. Validated once by the Localizer constructor (std::invalid_argument naming the
/// field); immutable afterwards. Defaults suit the simulator's default sensors (sim/README.md).
struct LocalizerConfig {
  /// The team's robot ids, in output order. Non-empty, unique, at most 64.
  std::vector<std::uint32_t> ugv_ids;

  // Camera and scene.
  /// Camera axes -> body axes (control.md 1.1 default: downward, diag(1, -1, -1)).
  Eigen::Matrix3d R_BC = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  Eigen::Vector3d t_BC_m = Eigen::Vector3d::Zero();  ///< camera centre in B, m
  double feature_height_m = 0.0;  ///< h_G: height of the UGV markers above the ground, m
  double min_depth_m = 0.05;      ///< camera must be at least this far above the marker plane

  // Sensor noise (standard deviations).
  double pixel_sigma_px = 1.0;
  double attitude_sigma_rad = 0.0035;  ///< per-axis attitude error of the IMU estimate
  double altimeter_sigma_m = 0.02;
  double uav_velocity_sigma_m_s = 0.1;  ///< UAV displacement error per frame = this x dt
  double uav_max_speed_m_s = 3.0;       ///< bounds the UAV displacement while velocity is stale
  double odometry_scale_sigma = 0.05;   ///< relative error of an odometry displacement
  double odometry_sigma_m_s = 0.02;     ///< absolute odometry displacement error rate
  double heading_drift_sigma_rad_sqrt_s = 0.02;  ///< random walk of phi_i (odometry heading drift)
  double ugv_max_speed_m_s = 1.0;  ///< bounds a UGV displacement while its odometry is stale
  double odometry_jump_m = 0.25;   ///< a jump this much beyond ugv_max_speed x dt = odometry reset

  // Association and track life.
  double gate_chi2 = 13.8;         ///< Mahalanobis gate, 2 dof (13.8 = 99.9 %)
  double lost_after_s = 1.0;       ///< a confirmed track not updated for this long is LOST
  double prior_max_sigma_m = 0.3;  ///< a LOST track's prediction is kept (and can re-acquire
                                   ///< by gating) while its position sigma is below this
  int reacquire_hits = 3;          ///< consecutive gated hits that re-confirm a LOST track

  // Identity by motion consistency.
  double identity_window_s = 2.0;      ///< longest trajectory compared with the odometry
  double identity_min_window_s = 0.5;  ///< shortest one
  int identity_min_samples = 10;       ///< fewest points in it
  double registration_sigma_m = 0.01;  ///< residual per point beyond the camera noise (odometry
                                       ///< errors, UAV dead-reckoning drift), m
  double identity_accept = 4.0;        ///< a pairing is consistent if chi^2 / dof is below this
  double identity_margin = 20.0;   ///< every alternative pairing must be worse by this much chi^2
  double integrity_reject = 16.0;  ///< a confirmed track whose recent chi^2 / dof exceeds this
                                   ///< against its own odometry is dropped and re-identified
  double phi_known_sigma_rad = 0.35;     ///< below: phi_i is used to rotate odometry (EKF state)
  double phi_floor_sigma_rad = 0.02;     ///< lower bound of phi_i's sigma from a registration
  double heading_valid_sigma_rad = 0.1;  ///< below: the heading is reported valid

  // Anonymous point tracks (candidates for identification).
  double candidate_gate_m = 0.08;    ///< gate radius, plus 0.5 ugv_max_speed x time since seen
  double candidate_timeout_s = 0.3;  ///< a candidate unseen for this long is dropped
  int max_candidates = 32;

  // Stale inputs: a sample older than this, at the frame's time, is stale.
  double attitude_timeout_s = 0.5;
  double altimeter_timeout_s = 0.5;
  double velocity_timeout_s = 0.5;
  double odometry_timeout_s = 0.5;

  // Sizes.
  int max_image_points = 96;  ///< idl kMaxImagePoints; a frame with more is refused
  int history_frames = 128;   ///< frames kept for the identity test (bounds identity_window_s)
};

/// Odometry of one UGV (coop::Odometry): feature point in its odometry frame, body twist.
struct OdometrySample {
  std::uint32_t robot_id = 0;
  double time_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  double linear_m_s = 0.0;
  double angular_rad_s = 0.0;
};

/// IMU attitude estimate R_A (body -> world) and gyro rate (body axes).
struct AttitudeSample {
  double time_s = 0.0;
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();
};

/// Altimeter: height of the body origin above the ground, m.
struct AltitudeSample {
  double time_s = 0.0;
  double height_m = 0.0;
};

/// UAV velocity sensor, world axes.
struct VelocitySample {
  double time_s = 0.0;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
};

/// One camera frame: anonymous, unordered points (pixels) and the intrinsics.
struct CameraFrame {
  double time_s = 0.0;
  Intrinsics intrinsics;
  std::vector<Eigen::Vector2d> points_px;  ///< (u, v) = (column, row)
};

/// Estimate of one UGV for one frame.
struct UgvEstimate {
  std::uint32_t robot_id = 0;
  TrackStatus status = TrackStatus::kLost;
  /// Feature point in C, m (zero when nothing is known).
  Eigen::Vector3d position_c_m = Eigen::Vector3d::Zero();
  /// Covariance of position_c_m, m^2 (1e6 I when nothing is known).
  Eigen::Matrix3d covariance_c_m2 = Eigen::Matrix3d::Identity();
  double heading_rad = 0.0;  ///< heading in W (odometry heading + phi_i), when valid
  bool heading_valid = false;
  double since_update_s = 0.0;  ///< since the last associated point (or the first frame)
  bool in_view = false;         ///< the estimate projects into the image
  bool odometry_fresh = false;  ///< this UGV's odometry was fresh at the frame's time
};

/// Output of one camera frame.
struct Estimates {
  double time_s = 0.0;  ///< the frame's time
  /// Attitude and altitude were fresh: the frame's points were used. When false, every track
  /// was predicted only and the UAV fields hold the last known values (identity / 0 if none).
  bool uav_state_fresh = false;
  bool velocity_fresh = false;  ///< the UAV displacement came from the velocity sensor
  Eigen::Quaterniond uav_attitude = Eigen::Quaterniond::Identity();  ///< R_A used, B -> W
  Eigen::Vector3d uav_angular_velocity_rad_s = Eigen::Vector3d::Zero();
  double uav_height_m = 0.0;      ///< altimeter value used
  std::vector<UgvEstimate> ugvs;  ///< one per configured id, in LocalizerConfig order
  int points = 0;                 ///< points in the frame
  int points_used = 0;            ///< back-projected to the marker plane
  int points_assigned = 0;        ///< associated with a track
};

/// Refusals of one input stream, by reason.
struct RejectCounts {
  std::uint64_t non_finite = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t unknown_id = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t wrong_size = 0;
  std::uint64_t total() const {
    return non_finite + out_of_range + unknown_id + out_of_order + wrong_size;
  }
};

/// Everything the localizer counts, for status and tests.
struct Counters {
  RejectCounts camera;
  RejectCounts attitude;
  RejectCounts altitude;
  RejectCounts velocity;
  RejectCounts odometry;
  std::uint64_t frames = 0;                    ///< frames processed
  std::uint64_t frames_without_uav_state = 0;  ///< ... with stale attitude or altitude
  std::uint64_t points_unusable = 0;           ///< rays not reaching the marker plane
  std::uint64_t points_assigned = 0;
  std::uint64_t points_unassigned = 0;       ///< handed to the candidate tracker
  std::uint64_t identity_confirmations = 0;  ///< tracks started by motion consistency
  std::uint64_t reacquisitions = 0;          ///< LOST tracks re-confirmed by gating
  std::uint64_t identity_drops = 0;          ///< tracks dropped by the integrity test
  std::uint64_t tracks_lost = 0;             ///< confirmed -> LOST transitions
  std::uint64_t odometry_resets = 0;         ///< odometry frames restarted (jumps)
  std::uint64_t phi_bootstraps = 0;          ///< phi_i found from a confirmed track's history
  /// All refused inputs.
  std::uint64_t rejected() const {
    return camera.total() + attitude.total() + altitude.total() + velocity.total() +
           odometry.total();
  }
};

/// The relative localizer. See the file comment and README.md.
class Localizer {
 public:
  /// Validates `config`; throws std::invalid_argument naming the offending field.
  explicit Localizer(LocalizerConfig config);
  ~Localizer();
  Localizer(Localizer&&) noexcept;
  Localizer& operator=(Localizer&&) noexcept;
  Localizer(const Localizer&) = delete;
  Localizer& operator=(const Localizer&) = delete;

  InputResult on_odometry(const OdometrySample& sample);
  InputResult on_attitude(const AttitudeSample& sample);
  InputResult on_altitude(const AltitudeSample& sample);
  InputResult on_velocity(const VelocitySample& sample);
  /// Processes one frame. Returns nullopt (and, if given, the reason in `result`) when the
  /// frame is refused; a refused frame changes nothing.
  std::optional<Estimates> on_camera(const CameraFrame& frame, InputResult* result = nullptr);

  /// Starts UGV `id`'s track from a known placement (the scenario's start poses): its
  /// horizontal position relative to the camera centre r = x_i - p_C (world axes, m) with
  /// standard deviation `sigma_m` (< prior_max_sigma_m), and, if known, the rotation of its
  /// odometry frame in W (its start heading). Identity is then confirmed by
  /// `reacquire_hits` gated points, as for a re-acquisition; without a prior a UGV is identified
  /// from its motion only, so a team that starts at rest stays unidentified. Returns false for
  /// an unknown id or a non-finite/out-of-range value (nothing changes).
  bool seed(std::uint32_t id, const Eigen::Vector2d& r_world_m, double sigma_m,
            std::optional<double> odometry_rotation_rad);

  const LocalizerConfig& config() const;
  const Counters& counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Throws std::invalid_argument naming the first invalid field of `config`.
void validate(const LocalizerConfig& config);

}  // namespace coop::localizer
