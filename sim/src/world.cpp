#include "coop/sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace coop::sim {
namespace {

/// Two bodies closer than the sum of their radii plus this are in contact.
constexpr double kContactToleranceM = 1e-6;
/// Sliding steps per UGV and physics step: hit, slide along the first surface, stop at a second.
constexpr int kMaxContactIterations = 3;
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

const WorldConfig& validated(const WorldConfig& config) {
  validate(config);
  return config;
}

bool update_freshness(bool& was_fresh, bool received, double stamp_s, double timeout_s,
                      double now_s, std::uint64_t& stale_events) {
  const bool fresh = received && (now_s - stamp_s) <= timeout_s;
  if (was_fresh && !fresh) {
    ++stale_events;
  }
  was_fresh = fresh;
  return fresh;
}

}  // namespace

World::World(const WorldConfig& config)
    : config_(validated(config)),
      step_s_(1.0 / config_.physics_hz),
      uav_model_(config_.uav.params, config_.gravity_m_s2),
      wind_(config_.wind, derive_seed(config_.seed, StreamKind::kWind)),
      imu_clock_(config_.sensors.imu.rate_hz, config_.physics_hz, config_.sensors.imu.phase_s),
      altimeter_clock_(config_.sensors.altimeter.rate_hz, config_.physics_hz,
                       config_.sensors.altimeter.phase_s),
      velocity_clock_(config_.sensors.velocity.rate_hz, config_.physics_hz,
                      config_.sensors.velocity.phase_s),
      camera_clock_(config_.sensors.camera.rate_hz, config_.physics_hz,
                    config_.sensors.camera.phase_s),
      encoder_clock_(config_.sensors.encoders.rate_hz, config_.physics_hz,
                     config_.sensors.encoders.phase_s),
      laser_clock_(config_.sensors.laser.rate_hz, config_.physics_hz,
                   config_.sensors.laser.phase_s),
      ground_truth_clock_(config_.sensors.ground_truth.rate_hz, config_.physics_hz,
                          config_.sensors.ground_truth.phase_s),
      imu_(config_.sensors.imu, derive_seed(config_.seed, StreamKind::kImu)),
      altimeter_rng_(derive_seed(config_.seed, StreamKind::kAltimeter)),
      velocity_rng_(derive_seed(config_.seed, StreamKind::kVelocity)),
      camera_(config_.sensors.camera, derive_seed(config_.seed, StreamKind::kCamera)) {
  uav_.position_m = config_.uav.position_m;
  uav_.attitude =
      Eigen::Quaterniond(Eigen::AngleAxisd(config_.uav.yaw_rad, Eigen::Vector3d::UnitZ()));
  ideal_yaw_rad_ = wrap_angle_rad(config_.uav.yaw_rad);
  if (config_.uav.start_at_hover_speed && !config_.ideal_kinematics) {
    uav_.rotor_speed_rad_s.fill(uav_model_.hover_speed_rad_s());
  }
  uav_.on_ground = uav_.position_m.z() <= 0.0;

  const std::size_t n = config_.ugvs.size();
  const UgvParams& params = config_.ugv_params;
  ugvs_.resize(n);
  id_to_index_.reserve(n);
  encoders_.reserve(n);
  lasers_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const UgvConfig& ugv = config_.ugvs[i];
    ugvs_[i].heading_rad = wrap_angle_rad(ugv.heading_rad);
    ugvs_[i].axle_position_m = axle_from_feature_m(params, ugv.position_m, ugvs_[i].heading_rad);
    id_to_index_.emplace_back(ugv.id, i);
    encoders_.emplace_back(config_.sensors.encoders,
                           derive_seed(config_.seed, StreamKind::kEncoders, ugv.id));
    lasers_.emplace_back(config_.sensors.laser,
                         derive_seed(config_.seed, StreamKind::kLaser, ugv.id));
  }
  std::sort(id_to_index_.begin(), id_to_index_.end());

  wheel_commands_.resize(n);
  ugv_velocity_commands_.resize(n);
  ugv_clocks_.resize(n);
  start_axle_m_.resize(n);
  free_axle_m_.resize(n);
  order_.resize(n);
  order_x_m_.resize(n);
  rank_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    order_[i] = i;
  }
  in_contact_.assign(n, 0);
  sort_by_x();
  detect_contacts(0.0);
  was_in_contact_ = in_contact_;

  features_m_.resize(n);
  laser_candidates_.reserve(n + config_.obstacles.size());
  output_.ugvs.resize(n);
  for (UgvOutput& ugv : output_.ugvs) {
    ugv.scan.sample.ranges_m.reserve(config_.sensors.laser.rays);
  }
  output_.camera.sample.points.reserve(n + config_.sensors.camera.max_points);
  output_.ground_truth.sample.ugvs.reserve(n);
  output_.ground_truth.sample.obstacles.reserve(config_.obstacles.size());
}

bool World::set_rotor_command(const RotorCommand& command) {
  bool finite = std::isfinite(command.stamp_s);
  for (double speed : command.rotor_speed_rad_s) {
    finite = finite && std::isfinite(speed);
  }
  if (config_.ideal_kinematics || !finite || command.stamp_s < uav_clock_.stamp_s) {
    ++stats_.rejected_commands;
    return false;
  }
  rotor_command_ = command;
  uav_clock_.stamp_s = command.stamp_s;
  uav_clock_.valid_for_s = 0.0;
  uav_clock_.received = true;
  return true;
}

bool World::set_wheel_command(const WheelCommand& command) {
  const std::optional<std::size_t> index = ugv_index(command.robot_id);
  const bool finite = std::isfinite(command.stamp_s) && std::isfinite(command.left_rad_s) &&
                      std::isfinite(command.right_rad_s);
  if (config_.ideal_kinematics || !index || !finite ||
      command.stamp_s < ugv_clocks_[*index].stamp_s) {
    ++stats_.rejected_commands;
    return false;
  }
  wheel_commands_[*index] = command;
  CommandClock& clock = ugv_clocks_[*index];
  clock.stamp_s = command.stamp_s;
  clock.valid_for_s = 0.0;
  clock.received = true;
  return true;
}

bool World::set_uav_velocity_command(const UavVelocityCommand& command) {
  const bool finite = std::isfinite(command.stamp_s) && command.velocity_m_s.allFinite() &&
                      std::isfinite(command.yaw_rate_rad_s) && std::isfinite(command.valid_for_s);
  if (!config_.ideal_kinematics || !finite || command.stamp_s < uav_clock_.stamp_s) {
    ++stats_.rejected_commands;
    return false;
  }
  uav_velocity_command_ = command;
  uav_clock_.stamp_s = command.stamp_s;
  uav_clock_.valid_for_s = command.valid_for_s;
  uav_clock_.received = true;
  return true;
}

bool World::set_ugv_velocity_command(const UgvVelocityCommand& command) {
  const std::optional<std::size_t> index = ugv_index(command.robot_id);
  const bool finite = std::isfinite(command.stamp_s) && command.velocity_m_s.allFinite() &&
                      std::isfinite(command.valid_for_s);
  if (!config_.ideal_kinematics || !index || !finite ||
      command.stamp_s < ugv_clocks_[*index].stamp_s) {
    ++stats_.rejected_commands;
    return false;
  }
  ugv_velocity_commands_[*index] = command;
  CommandClock& clock = ugv_clocks_[*index];
  clock.stamp_s = command.stamp_s;
  clock.valid_for_s = command.valid_for_s;
  clock.received = true;
  return true;
}

std::optional<std::size_t> World::ugv_index(std::uint32_t robot_id) const {
  const auto it = std::lower_bound(id_to_index_.begin(), id_to_index_.end(), robot_id,
                                   [](const std::pair<std::uint32_t, std::size_t>& entry,
                                      std::uint32_t id) { return entry.first < id; });
  if (it == id_to_index_.end() || it->first != robot_id) {
    return std::nullopt;
  }
  return it->second;
}

Eigen::Vector2d World::ugv_feature_m(std::size_t index) const {
  return feature_point_m(config_.ugv_params, ugvs_[index]);
}

void World::set_uav_state(const QuadrotorState& state) {
  uav_ = state;
  uav_.attitude.normalize();
  const Eigen::Quaterniond& q = uav_.attitude;
  ideal_yaw_rad_ = std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                              1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

void World::set_ugv_state(std::size_t index, const UgvState& state) {
  ugvs_[index] = state;
  sort_by_x();
}

const StepOutput& World::step() {
  const double now_s = sim_time_s();
  step_uav(now_s);
  step_ugvs(now_s);
  wind_.advance(step_s_);
  ++steps_;
  stats_.steps = steps_;
  emit_sensors();
  return output_;
}

void World::step_uav(double now_s) {
  const double timeout_s =
      uav_clock_.valid_for_s > 0.0 ? uav_clock_.valid_for_s : config_.command_timeout_s;
  const bool fresh = update_freshness(uav_clock_.was_fresh, uav_clock_.received, uav_clock_.stamp_s,
                                      timeout_s, now_s, stats_.uav_stale_events);
  stats_.uav_command_fresh = fresh;
  if (!fresh) {
    ++stats_.uav_safe_steps;
  }
  const Eigen::Vector3d velocity_before = uav_.velocity_m_s;

  if (config_.ideal_kinematics) {
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
    double yaw_rate_rad_s = 0.0;
    if (fresh) {
      velocity = uav_velocity_command_.velocity_m_s;
      yaw_rate_rad_s = uav_velocity_command_.yaw_rate_rad_s;
    }
    uav_.position_m += velocity * step_s_;
    if (uav_.position_m.z() < 0.0) {
      uav_.position_m.z() = 0.0;
      velocity.z() = 0.0;
    }
    ideal_yaw_rad_ = wrap_angle_rad(ideal_yaw_rad_ + yaw_rate_rad_s * step_s_);
    uav_.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(ideal_yaw_rad_, Eigen::Vector3d::UnitZ()));
    uav_.velocity_m_s = velocity;
    uav_.angular_velocity_rad_s = Eigen::Vector3d(0.0, 0.0, yaw_rate_rad_s);
    uav_.rotor_speed_rad_s.fill(0.0);
    uav_.on_ground = uav_.position_m.z() <= 0.0;
  } else {
    RotorSpeeds command{};
    if (fresh) {
      command = rotor_command_.rotor_speed_rad_s;
    } else {
      switch (config_.uav_safe_mode) {
        case UavSafeMode::kHover:
          if (!uav_.on_ground) {
            command = uav_model_.stabilize(uav_, Eigen::Vector3d::Zero());
          }
          break;
        case UavSafeMode::kLand:
          if (!uav_.on_ground) {
            command = uav_model_.stabilize(
                uav_, Eigen::Vector3d(0.0, 0.0, -config_.failsafe_descent_speed_m_s));
          }
          break;
        case UavSafeMode::kHoldTrim:
          command.fill(uav_model_.hover_speed_rad_s());
          break;
      }
    }
    uav_model_.step(uav_, command, wind_.velocity_m_s(), step_s_);
  }
  uav_acceleration_m_s2_ = (uav_.velocity_m_s - velocity_before) / step_s_;
}

void World::step_ugvs(double now_s) {
  const std::size_t n = ugvs_.size();
  const UgvParams& params = config_.ugv_params;
  double max_displacement_m = 0.0;
  std::uint32_t fresh_count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    CommandClock& clock = ugv_clocks_[i];
    const double timeout_s =
        clock.valid_for_s > 0.0 ? clock.valid_for_s : config_.command_timeout_s;
    const bool fresh = update_freshness(clock.was_fresh, clock.received, clock.stamp_s, timeout_s,
                                        now_s, stats_.ugv_stale_events);
    if (fresh) {
      ++fresh_count;
    } else {
      ++stats_.ugv_safe_steps;
    }
    UgvState& ugv = ugvs_[i];
    start_axle_m_[i] = ugv.axle_position_m;
    if (config_.ideal_kinematics) {
      const Eigen::Vector2d velocity =
          fresh ? ugv_velocity_commands_[i].velocity_m_s : Eigen::Vector2d::Zero();
      step_feature_integrator(params, ugv, velocity, step_s_);
    } else {
      const WheelCommand& command = wheel_commands_[i];
      step_unicycle(params, ugv, fresh ? command.left_rad_s : 0.0,
                    fresh ? command.right_rad_s : 0.0, step_s_);
    }
    free_axle_m_[i] = ugv.axle_position_m;
    ugv.axle_position_m = start_axle_m_[i];
    max_displacement_m = std::max(max_displacement_m, (free_axle_m_[i] - start_axle_m_[i]).norm());
  }
  stats_.ugv_commands_fresh = fresh_count;

  std::fill(in_contact_.begin(), in_contact_.end(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    resolve_contacts(i, max_displacement_m);
  }
  detect_contacts(max_displacement_m);
  for (std::size_t i = 0; i < n; ++i) {
    if (in_contact_[i] != 0 && was_in_contact_[i] == 0) {
      ++stats_.contacts;
    }
    was_in_contact_[i] = in_contact_[i];
  }
  sort_by_x();
}

template <typename F>
void World::for_each_neighbour(std::size_t i, double bound_m, F&& f) const {
  const std::size_t k0 = rank_[i];
  const double x0 = order_x_m_[k0];
  for (std::size_t k = k0; k-- > 0;) {
    if (x0 - order_x_m_[k] > bound_m) {
      break;
    }
    f(order_[k]);
  }
  for (std::size_t k = k0 + 1; k < order_.size(); ++k) {
    if (order_x_m_[k] - x0 > bound_m) {
      break;
    }
    f(order_[k]);
  }
}

void World::resolve_contacts(std::size_t i, double max_displacement_m) {
  UgvState& ugv = ugvs_[i];
  Eigen::Vector2d position = start_axle_m_[i];
  Eigen::Vector2d displacement = free_axle_m_[i] - position;
  const double radius = config_.ugv_params.body_radius_m;
  const double bound_m = 2.0 * radius + 2.0 * max_displacement_m + kContactToleranceM;
  bool hit = false;
  for (int iteration = 0; iteration < kMaxContactIterations; ++iteration) {
    if (displacement.squaredNorm() == 0.0) {
      break;
    }
    double best_t = 1.0;
    Eigen::Vector2d best_center = Eigen::Vector2d::Zero();
    std::size_t best_robot = kNone;
    for (const Circle& obstacle : config_.obstacles) {
      const double t =
          time_of_impact(position, displacement, obstacle.center_m, radius + obstacle.radius_m);
      if (t < best_t) {
        best_t = t;
        best_center = obstacle.center_m;
        best_robot = kNone;
      }
    }
    for_each_neighbour(i, bound_m, [&](std::size_t j) {
      const double t =
          time_of_impact(position, displacement, ugvs_[j].axle_position_m, 2.0 * radius);
      if (t < best_t) {
        best_t = t;
        best_center = ugvs_[j].axle_position_m;
        best_robot = j;
      }
    });
    if (best_t >= 1.0) {
      position += displacement;
      displacement.setZero();
      break;
    }
    hit = true;
    if (best_robot != kNone) {
      in_contact_[best_robot] = 1;
    }
    const Eigen::Vector2d contact = position + best_t * displacement;
    const Eigen::Vector2d normal = (contact - best_center).normalized();
    Eigen::Vector2d remaining = (1.0 - best_t) * displacement;
    const double inward = remaining.dot(normal);
    if (inward < 0.0) {
      remaining -= inward * normal;
    }
    position = contact;
    displacement = remaining;
  }
  ugv.axle_position_m = position;
  if (hit) {
    in_contact_[i] = 1;
    const double mid_heading = ugv.heading_rad - 0.5 * ugv.angular_speed_rad_s * step_s_;
    ugv.linear_speed_m_s = (position - start_axle_m_[i])
                               .dot(Eigen::Vector2d(std::cos(mid_heading), std::sin(mid_heading))) /
                           step_s_;
  }
}

void World::detect_contacts(double max_displacement_m) {
  const double radius = config_.ugv_params.body_radius_m;
  const double robot_touch_sq = std::pow(2.0 * radius + kContactToleranceM, 2);
  const double bound_m = 2.0 * radius + 2.0 * max_displacement_m + kContactToleranceM;
  for (std::size_t i = 0; i < ugvs_.size(); ++i) {
    const Eigen::Vector2d& p = ugvs_[i].axle_position_m;
    for (const Circle& obstacle : config_.obstacles) {
      const double touch = radius + obstacle.radius_m + kContactToleranceM;
      if ((p - obstacle.center_m).squaredNorm() <= touch * touch) {
        in_contact_[i] = 1;
      }
    }
    for_each_neighbour(i, bound_m, [&](std::size_t j) {
      if (j > i && (p - ugvs_[j].axle_position_m).squaredNorm() <= robot_touch_sq) {
        in_contact_[i] = 1;
        in_contact_[j] = 1;
      }
    });
  }
}

void World::sort_by_x() {
  // Insertion sort: the order barely changes between steps, so this is O(N) in practice.
  for (std::size_t k = 1; k < order_.size(); ++k) {
    const std::size_t index = order_[k];
    const double x = ugvs_[index].axle_position_m.x();
    std::size_t m = k;
    while (m > 0 && ugvs_[order_[m - 1]].axle_position_m.x() > x) {
      order_[m] = order_[m - 1];
      --m;
    }
    order_[m] = index;
  }
  for (std::size_t k = 0; k < order_.size(); ++k) {
    order_x_m_[k] = ugvs_[order_[k]].axle_position_m.x();
    rank_[order_[k]] = k;
  }
}

void World::emit_sensors() {
  const SensorsConfig& sensors = config_.sensors;
  const double now_s = sim_time_s();
  output_.step = steps_;
  output_.sim_time_s = now_s;

  output_.imu.fresh = sensors.imu.enabled && imu_clock_.due(steps_);
  if (output_.imu.fresh) {
    imu_.sample(uav_, uav_acceleration_m_s2_, config_.gravity_m_s2, now_s, output_.imu.sample);
  }

  output_.altimeter.fresh = sensors.altimeter.enabled && altimeter_clock_.due(steps_);
  if (output_.altimeter.fresh) {
    double height_m = uav_.position_m.z();
    if (sensors.altimeter.sigma_m > 0.0) {
      height_m += sensors.altimeter.sigma_m * altimeter_rng_.normal();
    }
    output_.altimeter.sample = {now_s, height_m};
  }

  output_.velocity.fresh = sensors.velocity.enabled && velocity_clock_.due(steps_);
  if (output_.velocity.fresh) {
    Eigen::Vector3d velocity = uav_.velocity_m_s;
    if (sensors.velocity.sigma_m_s > 0.0) {
      for (int axis = 0; axis < 3; ++axis) {
        velocity(axis) += sensors.velocity.sigma_m_s * velocity_rng_.normal();
      }
    }
    output_.velocity.sample = {now_s, velocity};
  }

  output_.camera.fresh = sensors.camera.enabled && camera_clock_.due(steps_);
  if (output_.camera.fresh) {
    for (std::size_t i = 0; i < ugvs_.size(); ++i) {
      features_m_[i] = ugv_feature_m(i);
    }
    camera_.sample(uav_, features_m_, now_s, output_.camera.sample);
  }

  const bool encoders_due = sensors.encoders.enabled && encoder_clock_.due(steps_);
  const bool laser_due = sensors.laser.enabled && laser_clock_.due(steps_);
  const double radius = config_.ugv_params.body_radius_m;
  const double laser_bound_m = sensors.laser.range_max_m + 2.0 * radius + kContactToleranceM;
  for (std::size_t i = 0; i < ugvs_.size(); ++i) {
    const UgvState& ugv = ugvs_[i];
    const std::uint32_t id = config_.ugvs[i].id;
    UgvOutput& out = output_.ugvs[i];
    out.encoders.fresh = encoders_due;
    if (encoders_due) {
      encoders_[i].sample(ugv.left_angle_rad, ugv.right_angle_rad, ugv.left_wheel_rad_s,
                          ugv.right_wheel_rad_s, id, now_s, out.encoders.sample);
    }
    out.scan.fresh = laser_due;
    if (laser_due) {
      laser_candidates_.assign(config_.obstacles.begin(), config_.obstacles.end());
      for_each_neighbour(i, laser_bound_m, [&](std::size_t j) {
        laser_candidates_.push_back({ugvs_[j].axle_position_m, radius});
      });
      lasers_[i].sample(ugv.axle_position_m, ugv.heading_rad, laser_candidates_, id, now_s,
                        out.scan.sample);
    }
  }

  output_.ground_truth.fresh = sensors.ground_truth.enabled && ground_truth_clock_.due(steps_);
  if (output_.ground_truth.fresh) {
    fill_ground_truth(output_.ground_truth.sample);
  }
}

void World::fill_ground_truth(GroundTruth& out) const {
  out.sim_time_s = sim_time_s();
  out.uav.position_m = uav_.position_m;
  out.uav.attitude = uav_.attitude;
  out.uav.velocity_m_s = uav_.velocity_m_s;
  out.uav.angular_velocity_rad_s = uav_.angular_velocity_rad_s;
  out.uav.rotor_speed_rad_s = uav_.rotor_speed_rad_s;
  out.ugvs.resize(ugvs_.size());
  for (std::size_t i = 0; i < ugvs_.size(); ++i) {
    const UgvState& ugv = ugvs_[i];
    UgvTruth& truth = out.ugvs[i];
    truth.robot_id = config_.ugvs[i].id;
    truth.position_m = ugv_feature_m(i);
    truth.axle_position_m = ugv.axle_position_m;
    truth.heading_rad = ugv.heading_rad;
    truth.linear_speed_m_s = ugv.linear_speed_m_s;
    truth.angular_speed_rad_s = ugv.angular_speed_rad_s;
    truth.in_contact = in_contact_[i] != 0;
  }
  out.obstacles.resize(config_.obstacles.size());
  for (std::size_t i = 0; i < config_.obstacles.size(); ++i) {
    out.obstacles[i].center_m = config_.obstacles[i].center_m;
    out.obstacles[i].radius_m = config_.obstacles[i].radius_m;
  }
  out.contacts = stats_.contacts;
}

}  // namespace coop::sim
