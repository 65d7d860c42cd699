/// @file
/// Synthetic, seeded scenario for the localizer tests: a UAV hovering and drifting with small
/// tilts over N UGVs on smooth paths, seen by a downward 640x480 pinhole camera (90 deg
/// horizontal field of view) with pixel noise, missed detections and false positives; IMU,
/// altimeter and velocity sensor with noise; per-UGV odometry in an unknown odometry frame
/// (random rotation and translation) with scale error, heading drift and noise. Ground truth
/// comes with every frame. The simulator library (sim/) was not usable when this was written,
/// so the tests carry their own generator (same sensor conventions as sim/README.md).
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "localizer.hpp"

namespace coop::localizer::test {

/// Feature point of a UGV in W as a function of time, m.
using Path = std::function<Eigen::Vector2d(double t_s)>;

struct ScenarioConfig {
  double duration_s = 60.0;
  std::uint64_t seed = 1;
  std::vector<std::uint32_t> ids;  ///< one per path
  std::vector<Path> paths;
  // UAV
  double uav_height_m = 3.0;
  double uav_drift_m = 0.4;    ///< amplitude of the slow horizontal motion
  double uav_tilt_rad = 0.05;  ///< amplitude of roll and pitch
  // Camera
  Intrinsics camera;
  Eigen::Matrix3d R_BC = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  ///< camera -> body
  Eigen::Vector3d t_BC_m = Eigen::Vector3d::Zero();  ///< camera centre in the body frame
  double pixel_sigma_px = 1.0;
  double miss_probability = 0.05;
  double false_positives_per_frame = 0.2;
  // Other sensors
  double attitude_sigma_rad = 0.0035;
  double gyro_sigma_rad_s = 0.005;
  double altimeter_sigma_m = 0.02;
  double velocity_sigma_m_s = 0.05;
  // Odometry errors
  double odometry_noise_m = 0.002;            ///< white, per sample
  double odometry_scale_sigma = 0.01;         ///< per-UGV scale error, drawn once
  double odometry_drift_sigma_rad_s = 0.002;  ///< per-UGV heading drift rate, drawn once
  double odometry_heading_rw_rad_sqrt_s = 0.003;
  /// Odometry of robot `id` is published at t only if this returns true (default: always).
  std::function<bool(std::uint32_t id, double t_s)> odometry_enabled;
  /// Attitude samples are published at t only if this returns true (default: always).
  std::function<bool(double t_s)> imu_enabled;
  /// Velocity samples are published at t only if this returns true (default: always).
  std::function<bool(double t_s)> velocity_enabled;
  /// Robot `id`'s odometry restarts (back to its pose at that time = new frame) at these times.
  std::function<bool(std::uint32_t id, double t_s)> odometry_restart;
};

/// Ground truth at one camera frame.
struct FrameTruth {
  double time_s = 0.0;
  std::vector<Eigen::Vector3d> position_c_m;  ///< every UGV's feature point in C
  std::vector<bool> in_view;                  ///< projects inside the image
  std::vector<double> heading_w_rad;
  std::vector<Eigen::Vector2d> position_w_m;
  int false_positives = 0;
};

/// The default test scenario: 4 UGVs, two of which (ids 1 and 2) pass head-on 0.15 m apart at
/// t = 8 s, one (id 4) leaves the field of view around t = 30 s and comes back.
ScenarioConfig default_scenario(std::uint64_t seed = 1);

/// Time of the close pass in default_scenario().
constexpr double kClosePassTime = 8.0;

/// Receives the generated samples in time order.
class SensorSink {
 public:
  virtual ~SensorSink() = default;
  virtual void attitude(const AttitudeSample& s) = 0;
  virtual void altitude(const AltitudeSample& s) = 0;
  virtual void velocity(const VelocitySample& s) = 0;
  virtual void odometry(const OdometrySample& s) = 0;
  virtual void camera(const CameraFrame& frame, const FrameTruth& truth) = 0;
};

class Scenario {
 public:
  explicit Scenario(ScenarioConfig config);

  /// Generates every sample from t = 0 to duration_s, in time order.
  void run(SensorSink& sink);

  /// Feeds every sample to `localizer`; calls `on_frame` after each frame with the estimates
  /// (nullopt if refused) and the truth.
  void run(Localizer& localizer,
           const std::function<void(const std::optional<Estimates>&, const FrameTruth&)>& on_frame);

  const ScenarioConfig& config() const { return config_; }

 private:
  struct UavPose {
    Eigen::Vector3d p;
    Eigen::Vector3d v;
    Eigen::Matrix3d R;
    Eigen::Vector3d w_body;
  };
  UavPose uav(double t) const;
  /// Heading of UGV i at t (calls in increasing t): the path tangent, or its opposite when
  /// the robot reverses (a differential-drive robot backs up without turning).
  double true_heading(std::size_t i, double t);

  ScenarioConfig config_;
  std::vector<double> last_heading_;
  std::mt19937_64 rng_;
};

}  // namespace coop::localizer::test
