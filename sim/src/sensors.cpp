#include "coop/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <utility>

namespace coop::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

double wrap_pi(double angle_rad) {
  double wrapped = std::remainder(angle_rad, kTwoPi);
  if (wrapped <= -kPi) {
    wrapped += kTwoPi;
  }
  return wrapped;
}

bool is_full_circle(double fov_rad) { return fov_rad >= kTwoPi - 1e-12; }

// Body-frame ray direction rotated into the world by the heading (cos, sin).
Eigen::Vector2d rotate(double cos_heading, double sin_heading, const Eigen::Vector2d& ray) {
  return {cos_heading * ray.x() - sin_heading * ray.y(),
          sin_heading * ray.x() + cos_heading * ray.y()};
}

Eigen::Vector3d normal3(RandomStream& rng, double sigma) {
  if (!(sigma > 0.0)) {
    return Eigen::Vector3d::Zero();
  }
  const double x = rng.normal();
  const double y = rng.normal();
  const double z = rng.normal();
  return sigma * Eigen::Vector3d(x, y, z);
}

// One step of a first-order Gauss-Markov bias driven by a random walk (RotorS / Kalibr form).
void advance_drift(RandomStream& rng, double random_walk, double correlation_time_s, double dt_s,
                   Eigen::Vector3d& drift) {
  if (!(random_walk > 0.0)) {
    return;
  }
  const double decay = std::exp(-dt_s / correlation_time_s);
  const double sigma = std::sqrt(random_walk * random_walk * correlation_time_s * 0.5 *
                                 (1.0 - std::exp(-2.0 * dt_s / correlation_time_s)));
  drift = decay * drift + normal3(rng, sigma);
}

}  // namespace

double CameraConfig::horizontal_fov_rad() const {
  return 2.0 * std::atan(0.5 * static_cast<double>(width_px) / fx_px);
}

double LaserConfig::angle_min_rad() const {
  if (rays <= 1) {
    return 0.0;
  }
  return is_full_circle(fov_rad) ? -kPi : -0.5 * fov_rad;
}

double LaserConfig::angle_increment_rad() const {
  if (rays <= 1) {
    return 0.0;
  }
  return is_full_circle(fov_rad) ? kTwoPi / rays : fov_rad / (rays - 1);
}

std::vector<Eigen::Vector2d> LaserConfig::ray_directions_body() const {
  const double angle_min = angle_min_rad();
  const double increment = angle_increment_rad();
  std::vector<Eigen::Vector2d> directions(rays);
  for (std::size_t k = 0; k < directions.size(); ++k) {
    const double angle = angle_min + static_cast<double>(k) * increment;
    directions[k] = Eigen::Vector2d(std::cos(angle), std::sin(angle));
  }
  return directions;
}

SensorsConfig SensorsConfig::without_noise() const {
  SensorsConfig ideal = *this;
  ideal.imu.attitude_sigma_rad = 0.0;
  ideal.imu.gyro_noise_density_rad_s_sqrt_hz = 0.0;
  ideal.imu.gyro_random_walk_rad_s2_sqrt_hz = 0.0;
  ideal.imu.gyro_turn_on_bias_sigma_rad_s = 0.0;
  ideal.imu.accel_noise_density_m_s2_sqrt_hz = 0.0;
  ideal.imu.accel_random_walk_m_s3_sqrt_hz = 0.0;
  ideal.imu.accel_turn_on_bias_sigma_m_s2 = 0.0;
  ideal.altimeter.sigma_m = 0.0;
  ideal.velocity.sigma_m_s = 0.0;
  ideal.camera.pixel_sigma_px = 0.0;
  ideal.camera.miss_probability = 0.0;
  ideal.camera.false_positives_per_frame = 0.0;
  ideal.encoders.ticks_per_revolution = 0;
  ideal.encoders.angle_sigma_rad = 0.0;
  ideal.encoders.rate_sigma_rad_s = 0.0;
  ideal.laser.sigma_m = 0.0;
  return ideal;
}

bool SampleClock::due(std::uint64_t steps_done) {
  if (steps_done < phase_steps_) {
    return false;
  }
  const auto sample = static_cast<std::uint64_t>(
      std::floor(static_cast<double>(steps_done - phase_steps_) * rate_hz_ / physics_hz_));
  if (sample > samples_) {
    samples_ = sample;
    return true;
  }
  return false;
}

ImuModel::ImuModel(const ImuConfig& config, std::uint64_t seed) : config_(config), rng_(seed) {
  gyro_turn_on_ = normal3(rng_, config_.gyro_turn_on_bias_sigma_rad_s);
  accel_turn_on_ = normal3(rng_, config_.accel_turn_on_bias_sigma_m_s2);
  gyro_bias_ = gyro_turn_on_;
  accel_bias_ = accel_turn_on_;
}

void ImuModel::sample(const QuadrotorState& state, const Eigen::Vector3d& acceleration_m_s2,
                      double gravity_m_s2, double sim_time_s, Imu& out) {
  const double period_s = 1.0 / config_.rate_hz;
  const Eigen::Matrix3d R = state.attitude.toRotationMatrix();
  const Eigen::Vector3d specific_force =
      R.transpose() * (acceleration_m_s2 + Eigen::Vector3d(0.0, 0.0, gravity_m_s2));

  advance_drift(rng_, config_.gyro_random_walk_rad_s2_sqrt_hz, config_.gyro_bias_correlation_time_s,
                period_s, gyro_drift_);
  advance_drift(rng_, config_.accel_random_walk_m_s3_sqrt_hz, config_.accel_bias_correlation_time_s,
                period_s, accel_drift_);
  gyro_bias_ = gyro_turn_on_ + gyro_drift_;
  accel_bias_ = accel_turn_on_ + accel_drift_;

  out.sim_time_s = sim_time_s;
  out.angular_velocity_rad_s =
      state.angular_velocity_rad_s + gyro_bias_ +
      normal3(rng_, config_.gyro_noise_density_rad_s_sqrt_hz / std::sqrt(period_s));
  out.specific_force_m_s2 =
      specific_force + accel_bias_ +
      normal3(rng_, config_.accel_noise_density_m_s2_sqrt_hz / std::sqrt(period_s));
  const Eigen::Vector3d attitude_error = normal3(rng_, config_.attitude_sigma_rad);
  const double angle = attitude_error.norm();
  if (angle > 0.0) {
    out.attitude =
        (state.attitude * Eigen::Quaterniond(Eigen::AngleAxisd(angle, attitude_error / angle)))
            .normalized();
  } else {
    out.attitude = state.attitude;
  }
}

CameraModel::CameraModel(const CameraConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {}

void CameraModel::sample(const QuadrotorState& uav, const std::vector<Eigen::Vector2d>& features_m,
                         double sim_time_s, CameraFeatures& out) {
  out.sim_time_s = sim_time_s;
  out.fx_px = config_.fx_px;
  out.fy_px = config_.fy_px;
  out.cx_px = config_.cx_px;
  out.cy_px = config_.cy_px;
  out.width_px = config_.width_px;
  out.height_px = config_.height_px;
  out.points.clear();

  const double width = static_cast<double>(config_.width_px);
  const double height = static_cast<double>(config_.height_px);
  const auto inside = [width, height](double u, double v) {
    return u >= 0.0 && u < width && v >= 0.0 && v < height;
  };

  const Eigen::Matrix3d R_A = uav.attitude.toRotationMatrix();
  const Eigen::Matrix3d R_WC = R_A * config_.R_BC;
  const Eigen::Vector3d p_C = uav.position_m + R_A * config_.t_BC_m;
  for (const Eigen::Vector2d& feature : features_m) {
    const Eigen::Vector3d r(feature.x() - p_C.x(), feature.y() - p_C.y(),
                            config_.marker_height_m - p_C.z());
    const Eigen::Vector3d P = R_WC.transpose() * r;
    if (!(P.z() > config_.min_depth_m)) {
      continue;
    }
    const Eigen::Vector2d s = P.head<2>() / P.z();
    double u = config_.fx_px * s.x() + config_.cx_px;
    double v = config_.fy_px * s.y() + config_.cy_px;
    if (!inside(u, v)) {
      continue;
    }
    if (config_.miss_probability > 0.0 && rng_.bernoulli(config_.miss_probability)) {
      continue;
    }
    if (config_.pixel_sigma_px > 0.0) {
      u += config_.pixel_sigma_px * rng_.normal();
      v += config_.pixel_sigma_px * rng_.normal();
      if (!inside(u, v)) {
        continue;
      }
    }
    out.points.push_back({u, v});
  }

  const std::uint32_t false_positives =
      rng_.poisson(config_.false_positives_per_frame, config_.max_points);
  for (std::uint32_t i = 0; i < false_positives; ++i) {
    const double u = width * rng_.uniform();
    const double v = height * rng_.uniform();
    out.points.push_back({u, v});
  }

  for (std::size_t i = out.points.size(); i > 1; --i) {
    std::swap(out.points[i - 1], out.points[rng_.below(i)]);
  }
  if (out.points.size() > config_.max_points) {
    out.points.resize(config_.max_points);
  }
}

namespace {

/// The ray table of a laser configuration, one per distinct (rays, fov) alive at a time.
std::shared_ptr<const std::vector<Eigen::Vector2d>> shared_ray_directions(
    const LaserConfig& config) {
  struct Entry {
    std::uint32_t rays;
    double fov_rad;
    std::weak_ptr<const std::vector<Eigen::Vector2d>> table;
  };
  static std::mutex mutex;
  static std::vector<Entry> tables;
  const std::lock_guard<std::mutex> lock(mutex);
  for (auto it = tables.begin(); it != tables.end();) {
    auto table = it->table.lock();
    if (table == nullptr) {
      it = tables.erase(it);
    } else if (it->rays == config.rays && it->fov_rad == config.fov_rad) {
      return table;
    } else {
      ++it;
    }
  }
  auto table = std::make_shared<const std::vector<Eigen::Vector2d>>(config.ray_directions_body());
  tables.push_back({config.rays, config.fov_rad, table});
  return table;
}

}  // namespace

LaserModel::LaserModel(const LaserConfig& config, std::uint64_t seed)
    : config_(config),
      rng_(seed),
      angle_min_rad_(config.angle_min_rad()),
      increment_rad_(config.angle_increment_rad()),
      rays_body_(shared_ray_directions(config)),
      ranges_m_(config.rays, std::numeric_limits<double>::infinity()) {}

void LaserModel::cover(const Eigen::Vector2d& origin_m, double heading_rad, const Circle& circle) {
  const Eigen::Vector2d d = circle.center_m - origin_m;
  const double distance_sq = d.squaredNorm();
  const double radius = circle.radius_m;
  if (distance_sq <= radius * radius) {
    return;
  }
  const double distance = std::sqrt(distance_sq);
  if (distance - radius > config_.range_max_m) {
    return;
  }
  const auto last = static_cast<long>(config_.rays) - 1;
  const double cos_heading = std::cos(heading_rad);
  const double sin_heading = std::sin(heading_rad);
  const double half_width = std::asin(radius / distance);
  const double bearing = wrap_pi(std::atan2(d.y(), d.x()) - heading_rad);
  for (int shift = -1; shift <= 1; ++shift) {
    const double lo = bearing - half_width + shift * kTwoPi - angle_min_rad_;
    const double hi = bearing + half_width + shift * kTwoPi - angle_min_rad_;
    // One extra ray on each side: the exact ray test below decides, so rounding in asin or
    // atan2 cannot drop a grazing hit.
    const long k_lo = std::max(0L, static_cast<long>(std::ceil(lo / increment_rad_)) - 1);
    const long k_hi = std::min(last, static_cast<long>(std::floor(hi / increment_rad_)) + 1);
    for (long k = k_lo; k <= k_hi; ++k) {
      const Eigen::Vector2d direction =
          rotate(cos_heading, sin_heading, (*rays_body_)[static_cast<std::size_t>(k)]);
      const double range = ray_circle_range_m(origin_m, direction, circle);
      auto& best = ranges_m_[static_cast<std::size_t>(k)];
      best = std::min(best, range);
    }
  }
}

void LaserModel::sample(const Eigen::Vector2d& origin_m, double heading_rad,
                        const std::vector<Circle>& candidates, std::uint32_t robot_id,
                        double sim_time_s, LaserScan& out) {
  std::fill(ranges_m_.begin(), ranges_m_.end(), std::numeric_limits<double>::infinity());
  if (config_.rays == 1) {
    const Eigen::Vector2d direction =
        rotate(std::cos(heading_rad), std::sin(heading_rad), (*rays_body_)[0]);
    for (const Circle& circle : candidates) {
      ranges_m_[0] = std::min(ranges_m_[0], ray_circle_range_m(origin_m, direction, circle));
    }
  } else {
    for (const Circle& circle : candidates) {
      cover(origin_m, heading_rad, circle);
    }
  }

  out.sim_time_s = sim_time_s;
  out.robot_id = robot_id;
  out.angle_min_rad = static_cast<float>(angle_min_rad_);
  out.angle_increment_rad = static_cast<float>(increment_rad_);
  out.range_min_m = static_cast<float>(config_.range_min_m);
  out.range_max_m = static_cast<float>(config_.range_max_m);
  out.ranges_m.resize(config_.rays);
  const double no_return = config_.range_max_m + 1.0;
  for (std::size_t k = 0; k < ranges_m_.size(); ++k) {
    double range = ranges_m_[k];
    if (std::isfinite(range) && config_.sigma_m > 0.0) {
      range += config_.sigma_m * rng_.normal();
    }
    if (!(range >= config_.range_min_m && range <= config_.range_max_m)) {
      range = no_return;
    }
    out.ranges_m[k] = static_cast<float>(range);
  }
}

void cast_rays_brute_force(const LaserConfig& config, const Eigen::Vector2d& origin_m,
                           double heading_rad, const std::vector<Circle>& circles,
                           std::vector<double>& ranges_m) {
  const std::vector<Eigen::Vector2d> rays = config.ray_directions_body();
  const double cos_heading = std::cos(heading_rad);
  const double sin_heading = std::sin(heading_rad);
  ranges_m.assign(config.rays, std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < config.rays; ++k) {
    const Eigen::Vector2d direction = rotate(cos_heading, sin_heading, rays[k]);
    for (const Circle& circle : circles) {
      ranges_m[k] = std::min(ranges_m[k], ray_circle_range_m(origin_m, direction, circle));
    }
  }
}

EncoderModel::EncoderModel(const EncoderConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {}

double EncoderModel::measure_angle(double angle_rad) {
  double measured = angle_rad;
  if (config_.ticks_per_revolution > 0) {
    const double tick_rad = kTwoPi / config_.ticks_per_revolution;
    measured = std::floor(angle_rad / tick_rad) * tick_rad;
  }
  if (config_.angle_sigma_rad > 0.0) {
    measured += config_.angle_sigma_rad * rng_.normal();
  }
  return measured;
}

void EncoderModel::sample(double left_angle_rad, double right_angle_rad, double left_rate_rad_s,
                          double right_rate_rad_s, std::uint32_t robot_id, double sim_time_s,
                          WheelEncoders& out) {
  out.sim_time_s = sim_time_s;
  out.robot_id = robot_id;
  out.left_angle_rad = measure_angle(left_angle_rad);
  out.right_angle_rad = measure_angle(right_angle_rad);
  out.left_rate_rad_s = left_rate_rad_s;
  out.right_rate_rad_s = right_rate_rad_s;
  if (config_.rate_sigma_rad_s > 0.0) {
    out.left_rate_rad_s += config_.rate_sigma_rad_s * rng_.normal();
    out.right_rate_rad_s += config_.rate_sigma_rad_s * rng_.normal();
  }
}

}  // namespace coop::sim
