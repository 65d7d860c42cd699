#include "coop/sim/world_config.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace coop::sim {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
/// Bodies may touch at start; round-off below this is not an overlap.
constexpr double kOverlapToleranceM = 1e-9;

std::string format(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

[[noreturn]] void fail(const std::string& field, const std::string& rule, const std::string& got) {
  throw std::invalid_argument("WorldConfig." + field + ": " + rule + " (got " + got + ")");
}

void finite(const std::string& field, double value) {
  if (!std::isfinite(value)) {
    fail(field, "must be finite", format(value));
  }
}

void positive(const std::string& field, double value) {
  finite(field, value);
  if (!(value > 0.0)) {
    fail(field, "must be > 0", format(value));
  }
}

void non_negative(const std::string& field, double value) {
  finite(field, value);
  if (!(value >= 0.0)) {
    fail(field, "must be >= 0", format(value));
  }
}

void probability(const std::string& field, double value) {
  finite(field, value);
  if (!(value >= 0.0 && value <= 1.0)) {
    fail(field, "must be in [0, 1]", format(value));
  }
}

void rate(const std::string& field, double rate_hz, double physics_hz) {
  positive(field, rate_hz);
  if (rate_hz > physics_hz) {
    fail(field, "must not exceed physics_hz = " + format(physics_hz), format(rate_hz));
  }
}

/// A sensor's phase: within its first period (then the samples stay one period apart).
void phase(const std::string& field, double phase_s, double rate_hz) {
  non_negative(field, phase_s);
  if (!(phase_s < 1.0 / rate_hz)) {
    fail(field, "must be below the sensor's period 1 / rate_hz = " + format(1.0 / rate_hz) + " s",
         format(phase_s));
  }
}

template <typename Derived>
void finite(const std::string& field, const Eigen::MatrixBase<Derived>& value) {
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    if (!std::isfinite(value(i))) {
      fail(field, "must be finite", "element " + std::to_string(i) + " = " + format(value(i)));
    }
  }
}

template <typename Derived>
void positive(const std::string& field, const Eigen::MatrixBase<Derived>& value) {
  static const char* const kAxes[] = {".x", ".y", ".z"};
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    positive(field + kAxes[i], value(i));
  }
}

template <typename Derived>
void non_negative(const std::string& field, const Eigen::MatrixBase<Derived>& value) {
  static const char* const kAxes[] = {".x", ".y", ".z"};
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    non_negative(field + kAxes[i], value(i));
  }
}

std::string indexed(const std::string& name, std::size_t index) {
  return name + "[" + std::to_string(index) + "]";
}

void validate_quadrotor(const QuadrotorParams& p, double gravity_m_s2) {
  const std::string f = "uav.params.";
  positive(f + "mass_kg", p.mass_kg);
  positive(f + "inertia_kg_m2", p.inertia_kg_m2);
  positive(f + "arm_length_m", p.arm_length_m);
  positive(f + "thrust_coefficient_n_s2", p.thrust_coefficient_n_s2);
  positive(f + "torque_coefficient_n_m_s2", p.torque_coefficient_n_m_s2);
  positive(f + "motor_time_constant_up_s", p.motor_time_constant_up_s);
  positive(f + "motor_time_constant_down_s", p.motor_time_constant_down_s);
  positive(f + "max_rotor_speed_rad_s", p.max_rotor_speed_rad_s);
  non_negative(f + "linear_drag_n_s_m", p.linear_drag_n_s_m);
  non_negative(f + "angular_drag_n_m_s", p.angular_drag_n_m_s);
  const double hover = hover_rotor_speed_rad_s(p, gravity_m_s2);
  if (!(p.max_rotor_speed_rad_s > hover)) {
    fail(f + "max_rotor_speed_rad_s",
         "must exceed the hover speed " + format(hover) + " rad/s (the UAV cannot lift its weight)",
         format(p.max_rotor_speed_rad_s));
  }
}

void validate_ugv_params(const UgvParams& p) {
  const std::string f = "ugv_params.";
  positive(f + "wheel_radius_m", p.wheel_radius_m);
  positive(f + "axle_length_m", p.axle_length_m);
  positive(f + "body_radius_m", p.body_radius_m);
  positive(f + "feature_offset_m", p.feature_offset_m);
  positive(f + "max_wheel_speed_rad_s", p.max_wheel_speed_rad_s);
  positive(f + "max_wheel_accel_rad_s2", p.max_wheel_accel_rad_s2);
}

void validate_wind(const WindConfig& w) {
  finite("wind.mean_m_s", w.mean_m_s);
  non_negative("wind.turbulence_sigma_m_s", w.turbulence_sigma_m_s);
  positive("wind.turbulence_time_constant_s", w.turbulence_time_constant_s);
  non_negative("wind.gust_rate_hz", w.gust_rate_hz);
  non_negative("wind.gust_peak_m_s", w.gust_peak_m_s);
  positive("wind.gust_duration_s", w.gust_duration_s);
}

void validate_sensors(const SensorsConfig& s, double physics_hz) {
  if (s.imu.enabled) {
    const std::string f = "sensors.imu.";
    rate(f + "rate_hz", s.imu.rate_hz, physics_hz);
    phase(f + "phase_s", s.imu.phase_s, s.imu.rate_hz);
    non_negative(f + "attitude_sigma_rad", s.imu.attitude_sigma_rad);
    non_negative(f + "gyro_noise_density_rad_s_sqrt_hz", s.imu.gyro_noise_density_rad_s_sqrt_hz);
    non_negative(f + "gyro_random_walk_rad_s2_sqrt_hz", s.imu.gyro_random_walk_rad_s2_sqrt_hz);
    positive(f + "gyro_bias_correlation_time_s", s.imu.gyro_bias_correlation_time_s);
    non_negative(f + "gyro_turn_on_bias_sigma_rad_s", s.imu.gyro_turn_on_bias_sigma_rad_s);
    non_negative(f + "accel_noise_density_m_s2_sqrt_hz", s.imu.accel_noise_density_m_s2_sqrt_hz);
    non_negative(f + "accel_random_walk_m_s3_sqrt_hz", s.imu.accel_random_walk_m_s3_sqrt_hz);
    positive(f + "accel_bias_correlation_time_s", s.imu.accel_bias_correlation_time_s);
    non_negative(f + "accel_turn_on_bias_sigma_m_s2", s.imu.accel_turn_on_bias_sigma_m_s2);
  }
  if (s.altimeter.enabled) {
    rate("sensors.altimeter.rate_hz", s.altimeter.rate_hz, physics_hz);
    phase("sensors.altimeter.phase_s", s.altimeter.phase_s, s.altimeter.rate_hz);
    non_negative("sensors.altimeter.sigma_m", s.altimeter.sigma_m);
  }
  if (s.velocity.enabled) {
    rate("sensors.velocity.rate_hz", s.velocity.rate_hz, physics_hz);
    phase("sensors.velocity.phase_s", s.velocity.phase_s, s.velocity.rate_hz);
    non_negative("sensors.velocity.sigma_m_s", s.velocity.sigma_m_s);
  }
  if (s.camera.enabled) {
    const CameraConfig& c = s.camera;
    const std::string f = "sensors.camera.";
    rate(f + "rate_hz", c.rate_hz, physics_hz);
    phase(f + "phase_s", c.phase_s, c.rate_hz);
    if (c.width_px == 0) {
      fail(f + "width_px", "must be > 0", "0");
    }
    if (c.height_px == 0) {
      fail(f + "height_px", "must be > 0", "0");
    }
    positive(f + "fx_px", c.fx_px);
    positive(f + "fy_px", c.fy_px);
    finite(f + "cx_px", c.cx_px);
    finite(f + "cy_px", c.cy_px);
    finite(f + "R_BC", c.R_BC.reshaped());
    const double orthogonality = (c.R_BC.transpose() * c.R_BC - Eigen::Matrix3d::Identity()).norm();
    if (orthogonality > 1e-9 || std::abs(c.R_BC.determinant() - 1.0) > 1e-9) {
      fail(f + "R_BC", "must be a rotation (orthonormal, det +1)",
           "||R^T R - I|| = " + format(orthogonality) + ", det = " + format(c.R_BC.determinant()));
    }
    finite(f + "t_BC_m", c.t_BC_m);
    positive(f + "min_depth_m", c.min_depth_m);
    finite(f + "marker_height_m", c.marker_height_m);
    non_negative(f + "pixel_sigma_px", c.pixel_sigma_px);
    probability(f + "miss_probability", c.miss_probability);
    if (c.max_points == 0 || c.max_points > kMaxImagePoints) {
      fail(f + "max_points", "must be in [1, " + std::to_string(kMaxImagePoints) + "]",
           std::to_string(c.max_points));
    }
    non_negative(f + "false_positives_per_frame", c.false_positives_per_frame);
    if (c.false_positives_per_frame > c.max_points) {
      fail(f + "false_positives_per_frame", "must not exceed max_points",
           format(c.false_positives_per_frame));
    }
  }
  if (s.encoders.enabled) {
    rate("sensors.encoders.rate_hz", s.encoders.rate_hz, physics_hz);
    phase("sensors.encoders.phase_s", s.encoders.phase_s, s.encoders.rate_hz);
    non_negative("sensors.encoders.angle_sigma_rad", s.encoders.angle_sigma_rad);
    non_negative("sensors.encoders.rate_sigma_rad_s", s.encoders.rate_sigma_rad_s);
  }
  if (s.laser.enabled) {
    const LaserConfig& l = s.laser;
    const std::string f = "sensors.laser.";
    rate(f + "rate_hz", l.rate_hz, physics_hz);
    phase(f + "phase_s", l.phase_s, l.rate_hz);
    if (l.rays == 0 || l.rays > kMaxLaserRays) {
      fail(f + "rays", "must be in [1, " + std::to_string(kMaxLaserRays) + "]",
           std::to_string(l.rays));
    }
    positive(f + "fov_rad", l.fov_rad);
    if (l.fov_rad > kTwoPi + 1e-12) {
      fail(f + "fov_rad", "must be <= 2 pi", format(l.fov_rad));
    }
    non_negative(f + "range_min_m", l.range_min_m);
    positive(f + "range_max_m", l.range_max_m);
    if (!(l.range_max_m > l.range_min_m)) {
      fail(f + "range_max_m", "must exceed range_min_m = " + format(l.range_min_m),
           format(l.range_max_m));
    }
    non_negative(f + "sigma_m", l.sigma_m);
  }
  if (s.ground_truth.enabled) {
    rate("sensors.ground_truth.rate_hz", s.ground_truth.rate_hz, physics_hz);
    phase("sensors.ground_truth.phase_s", s.ground_truth.phase_s, s.ground_truth.rate_hz);
  }
}

}  // namespace

void validate(const WorldConfig& config) {
  positive("physics_hz", config.physics_hz);
  positive("gravity_m_s2", config.gravity_m_s2);
  positive("command_timeout_s", config.command_timeout_s);
  positive("failsafe_descent_speed_m_s", config.failsafe_descent_speed_m_s);

  validate_quadrotor(config.uav.params, config.gravity_m_s2);
  finite("uav.position_m", config.uav.position_m);
  if (config.uav.position_m.z() < 0.0) {
    fail("uav.position_m.z", "must be >= 0 (above the ground)", format(config.uav.position_m.z()));
  }
  finite("uav.yaw_rad", config.uav.yaw_rad);

  validate_ugv_params(config.ugv_params);
  validate_wind(config.wind);
  validate_sensors(config.sensors, config.physics_hz);

  const UgvParams& params = config.ugv_params;
  for (std::size_t i = 0; i < config.obstacles.size(); ++i) {
    const Circle& obstacle = config.obstacles[i];
    finite(indexed("obstacles", i) + ".center_m", obstacle.center_m);
    positive(indexed("obstacles", i) + ".radius_m", obstacle.radius_m);
    for (std::size_t j = 0; j < i; ++j) {
      const Circle& other = config.obstacles[j];
      const double gap =
          (obstacle.center_m - other.center_m).norm() - obstacle.radius_m - other.radius_m;
      if (gap < -kOverlapToleranceM) {
        fail(indexed("obstacles", i), "overlaps " + indexed("obstacles", j),
             "penetration " + format(-gap) + " m");
      }
    }
  }

  for (std::size_t i = 0; i < config.ugvs.size(); ++i) {
    const UgvConfig& ugv = config.ugvs[i];
    const std::string field = indexed("ugvs", i);
    finite(field + ".position_m", ugv.position_m);
    finite(field + ".heading_rad", ugv.heading_rad);
    const Eigen::Vector2d axle = axle_from_feature_m(params, ugv.position_m, ugv.heading_rad);
    for (std::size_t j = 0; j < i; ++j) {
      const UgvConfig& other = config.ugvs[j];
      if (other.id == ugv.id) {
        fail(field + ".id", "duplicate of " + indexed("ugvs", j) + ".id", std::to_string(ugv.id));
      }
      const double gap =
          (axle - axle_from_feature_m(params, other.position_m, other.heading_rad)).norm() -
          2.0 * params.body_radius_m;
      if (gap < -kOverlapToleranceM) {
        fail(field + ".position_m", "overlaps " + indexed("ugvs", j) + " at start",
             "penetration " + format(-gap) + " m");
      }
    }
    for (std::size_t j = 0; j < config.obstacles.size(); ++j) {
      const Circle& obstacle = config.obstacles[j];
      const double gap =
          (axle - obstacle.center_m).norm() - params.body_radius_m - obstacle.radius_m;
      if (gap < -kOverlapToleranceM) {
        fail(field + ".position_m", "overlaps " + indexed("obstacles", j) + " at start",
             "penetration " + format(-gap) + " m");
      }
    }
  }
}

}  // namespace coop::sim
