/// @file
/// Sensor models. Every sensor runs at its own rate with its own seeded random stream; all noise
/// parameters at 0 give the ideal (paper's MATLAB) readings. Defaults are realistic,
/// Gazebo-like values; their sources are listed in sim/README.md.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coop/sim/geometry.hpp"
#include "coop/sim/messages.hpp"
#include "coop/sim/quadrotor.hpp"
#include "coop/sim/random.hpp"

namespace coop::sim {

/// IMU: attitude estimate, gyro and accelerometer. Gyro and accelerometer follow the RotorS /
/// Kalibr model (defaults: ADIS16448 as in RotorS gazebo_imu_plugin.h): a turn-on bias drawn
/// once, a first-order Gauss-Markov bias driven by the random walk, and white noise of density
/// sigma / sqrt(period).
struct ImuConfig {
  bool enabled = true;
  double rate_hz = 200.0;
  double phase_s = 0.0;                ///< samples at phase_s + n / rate_hz (a whole physics step)
  double attitude_sigma_rad = 0.0035;  ///< per-axis rotation noise of the attitude estimate
  double gyro_noise_density_rad_s_sqrt_hz = 2.0 * 35.0 / 3600.0 / 180.0 * 3.14159265358979;
  double gyro_random_walk_rad_s2_sqrt_hz = 2.0 * 4.0 / 3600.0 / 180.0 * 3.14159265358979;
  double gyro_bias_correlation_time_s = 1000.0;
  double gyro_turn_on_bias_sigma_rad_s = 0.5 / 180.0 * 3.14159265358979;
  double accel_noise_density_m_s2_sqrt_hz = 2.0 * 2.0e-3;
  double accel_random_walk_m_s3_sqrt_hz = 2.0 * 3.0e-3;
  double accel_bias_correlation_time_s = 300.0;
  double accel_turn_on_bias_sigma_m_s2 = 20.0e-3 * 9.8;
};

/// Altimeter: height of the body origin above the flat ground plus white noise.
struct AltimeterConfig {
  bool enabled = true;
  double rate_hz = 50.0;
  double phase_s = 0.0;   ///< samples at phase_s + n / rate_hz (a whole physics step)
  double sigma_m = 0.02;  ///< lidar-rangefinder class
};

/// Optical-flow / visual-odometry velocity sensor: world-frame velocity plus white noise.
/// Default 0.02 m/s per axis at 50 Hz (Gazebo odometry plugins commonly inject 0.01 m/s): the
/// UAV's horizontal position random-walks by 0.02 x sqrt(T / 50 Hz) per axis, 0.016 m after
/// 30 s, so a 30 s hover stays inside 0.1 m (agents/uav/README.md, "Hover").
struct VelocitySensorConfig {
  bool enabled = true;
  double rate_hz = 50.0;
  double phase_s = 0.0;  ///< samples at phase_s + n / rate_hz (a whole physics step)
  double sigma_m_s = 0.02;
};

/// Downward pinhole camera detecting UGV markers. Pixel coordinates u = f_x X/Z + c_x,
/// v = f_y Y/Z + c_y (control.md 1.3); a point is in the image when 0 <= u < width and
/// 0 <= v < height, and in front when Z > min_depth_m.
struct CameraConfig {
  bool enabled = true;
  double rate_hz = 30.0;
  double phase_s = 0.0;  ///< samples at phase_s + n / rate_hz (a whole physics step)
  std::uint32_t width_px = 640;
  std::uint32_t height_px = 480;
  double fx_px = 320.0;  ///< 90 deg horizontal field of view at 640 px
  double fy_px = 320.0;
  double cx_px = 320.0;
  double cy_px = 240.0;
  /// Camera axes -> body axes; default downward mounting diag(1, -1, -1) (control.md 1.1).
  Eigen::Matrix3d R_BC = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  Eigen::Vector3d t_BC_m = Eigen::Vector3d::Zero();  ///< camera centre in B
  double min_depth_m = 0.01;
  double marker_height_m = 0.0;  ///< h_G: the marker sits at (x_i, h_G) (control.md 1)
  double pixel_sigma_px = 1.0;
  double miss_probability = 0.02;           ///< each visible UGV independently
  double false_positives_per_frame = 0.05;  ///< Poisson mean, uniform over the image
  std::uint32_t max_points = static_cast<std::uint32_t>(kMaxImagePoints);  ///< random subset kept

  /// Horizontal field of view, rad.
  double horizontal_fov_rad() const;
};

/// Wheel encoders: quantized accumulated angles (a counter: floor to a tick) plus white noise,
/// and wheel rates plus white noise.
struct EncoderConfig {
  bool enabled = true;
  double rate_hz = 100.0;
  double phase_s = 0.0;  ///< samples at phase_s + n / rate_hz (a whole physics step)
  std::uint32_t ticks_per_revolution = 2765;  ///< Khepera III; 0 = no quantization
  double angle_sigma_rad = 0.0;
  double rate_sigma_rad_s = 0.05;
};

/// Planar laser range finder at the UGV's body centre (defaults: Hokuyo URG-04LX class).
/// Ray k points at angle_min + k increment (body frame, counter-clockwise). For fov < 2 pi,
/// angle_min = -fov/2 and increment = fov / (rays - 1) (both ends included); for a full circle,
/// angle_min = -pi and increment = 2 pi / rays; a single ray points forward. Returns beyond
/// range_max_m or below range_min_m read range_max_m + 1 (no return).
struct LaserConfig {
  bool enabled = true;
  double rate_hz = 10.0;
  double phase_s = 0.0;  ///< samples at phase_s + n / rate_hz (a whole physics step)
  std::uint32_t rays = 241;
  double fov_rad = 240.0 / 180.0 * 3.14159265358979323846;
  double range_min_m = 0.02;
  double range_max_m = 4.0;
  double sigma_m = 0.01;

  /// Angle of ray 0 in the body frame, rad.
  double angle_min_rad() const;
  /// Angle between consecutive rays, rad (0 for a single ray).
  double angle_increment_rad() const;
  /// Unit direction of every ray in the body frame, (cos, sin) of angle_min + k increment.
  std::vector<Eigen::Vector2d> ray_directions_body() const;
};

/// Ground-truth snapshot rate.
struct GroundTruthConfig {
  bool enabled = true;
  double rate_hz = 100.0;
  double phase_s = 0.0;  ///< samples at phase_s + n / rate_hz (a whole physics step)
};

/// All sensors.
struct SensorsConfig {
  ImuConfig imu;
  AltimeterConfig altimeter;
  VelocitySensorConfig velocity;
  CameraConfig camera;
  EncoderConfig encoders;
  LaserConfig laser;
  GroundTruthConfig ground_truth;

  /// The same sensors with every noise, bias, quantization, miss and false-positive
  /// parameter set to zero: the paper's ideal setting.
  SensorsConfig without_noise() const;
};

/// Decides at which physics steps a sensor of rate_hz samples: at the end of step k (time
/// (k + 1) dt) when floor((k + 1 - p) rate / physics) advances, p = phase_s in physics steps
/// (rounded). Computed from the step count, so there is no drift; exact for integer rates.
class SampleClock {
 public:
  SampleClock() = default;
  SampleClock(double rate_hz, double physics_hz, double phase_s = 0.0)
      : rate_hz_(rate_hz),
        physics_hz_(physics_hz),
        phase_steps_(static_cast<std::uint64_t>(std::llround(phase_s * physics_hz))) {}
  /// True when a sample is due at step count `steps_done` (steps completed so far).
  bool due(std::uint64_t steps_done);

 private:
  double rate_hz_ = 0.0;
  double physics_hz_ = 1.0;
  std::uint64_t phase_steps_ = 0;
  std::uint64_t samples_ = 0;
};

/// IMU model with its biases and random stream.
class ImuModel {
 public:
  ImuModel(const ImuConfig& config, std::uint64_t seed);
  /// Fills `out` from the true state, the true acceleration (W, m/s^2) over the last step and
  /// gravity; advances the biases by one IMU period.
  void sample(const QuadrotorState& state, const Eigen::Vector3d& acceleration_m_s2,
              double gravity_m_s2, double sim_time_s, Imu& out);

  /// Current total gyro bias (turn-on + drift), B, rad/s.
  const Eigen::Vector3d& gyro_bias_rad_s() const { return gyro_bias_; }
  /// Current total accelerometer bias, B, m/s^2.
  const Eigen::Vector3d& accel_bias_m_s2() const { return accel_bias_; }

 private:
  ImuConfig config_;
  RandomStream rng_;
  Eigen::Vector3d gyro_turn_on_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_turn_on_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();  ///< turn-on + Gauss-Markov
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_drift_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_drift_ = Eigen::Vector3d::Zero();
};

/// Camera model: projection, field-of-view check, misses, pixel noise, false positives and
/// shuffling. `out.points` must have capacity for features.size() + max_points to stay
/// allocation-free.
class CameraModel {
 public:
  CameraModel(const CameraConfig& config, std::uint64_t seed);
  /// Fills `out` for UAV state `uav` and the UGV feature points (W, ground plane) `features_m`.
  void sample(const QuadrotorState& uav, const std::vector<Eigen::Vector2d>& features_m,
              double sim_time_s, CameraFeatures& out);

 private:
  CameraConfig config_;
  RandomStream rng_;
};

/// Laser ray caster for one robot. Candidate circles (everything but the robot itself) are
/// given by the caller; a circle covers only the rays inside its angular extent, so the cost is
/// about (candidates + hit rays) instead of rays x candidates.
class LaserModel {
 public:
  LaserModel(const LaserConfig& config, std::uint64_t seed);
  /// Fills `out.ranges_m` (resized to rays) for a laser at origin_m with heading_rad.
  void sample(const Eigen::Vector2d& origin_m, double heading_rad,
              const std::vector<Circle>& candidates, std::uint32_t robot_id, double sim_time_s,
              LaserScan& out);
  /// The model's ray directions in the body frame (shared with every model of the same rays
  /// and field of view).
  const std::vector<Eigen::Vector2d>& ray_directions_body() const { return *rays_body_; }

 private:
  void cover(const Eigen::Vector2d& origin_m, double heading_rad, const Circle& circle);

  LaserConfig config_;
  RandomStream rng_;
  double angle_min_rad_;
  double increment_rad_;
  /// Shared by every model with the same rays and field of view (a team's lasers usually are
  /// identical: 30 copies of the 241-ray table were 115 kB of the simulator's memory).
  std::shared_ptr<const std::vector<Eigen::Vector2d>> rays_body_;
  std::vector<double> ranges_m_;
};

/// Exact ranges by testing every ray against every circle (reference for tests).
void cast_rays_brute_force(const LaserConfig& config, const Eigen::Vector2d& origin_m,
                           double heading_rad, const std::vector<Circle>& circles,
                           std::vector<double>& ranges_m);

/// Wheel encoder model for one robot.
class EncoderModel {
 public:
  EncoderModel(const EncoderConfig& config, std::uint64_t seed);
  /// Fills `out` from the true accumulated wheel angles (rad) and wheel rates (rad/s).
  void sample(double left_angle_rad, double right_angle_rad, double left_rate_rad_s,
              double right_rate_rad_s, std::uint32_t robot_id, double sim_time_s,
              WheelEncoders& out);

 private:
  double measure_angle(double angle_rad);

  EncoderConfig config_;
  RandomStream rng_;
};

}  // namespace coop::sim
