/// @file
/// Closes the loop around coop::ugv::Driver with the simulator's World (differential-drive
/// kinematics with wheel limits, contacts, encoders and laser at 1 kHz physics), as coop_sim and
/// coop_ugv would: the robot's encoder and scan samples are fed as the World emits them, the
/// driver steps at 100 Hz and its wheel command (or, in ideal-kinematics mode, its feature-point
/// velocity v_G + v_oa) reaches the World at the next physics step.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coop/sim/world.hpp"
#include "driver.hpp"

namespace coop::ugv::testing {

struct RobotSpec {
  std::uint32_t id = 1;
  Eigen::Vector2d feature_m = Eigen::Vector2d::Zero();  ///< start, W
  double heading_rad = 0.0;
};

struct UgvWorldOptions {
  bool noise = false;
  bool ideal_kinematics = false;
  std::uint64_t seed = 3;
  double control_hz = 100.0;
  std::vector<RobotSpec> robots = {RobotSpec{}};
  std::vector<coop::sim::Circle> obstacles;
  std::string oa_policy = kDefaultOaPolicy;
  std::function<void(coop::sim::WorldConfig&)> customize;
};

/// What an observer sees after each control step of robot `index`.
struct UgvSample {
  double t_s = 0.0;
  std::size_t index = 0;
  const DriverOutput* output = nullptr;
};

inline coop::sim::WorldConfig ugv_world_config(const UgvWorldOptions& o) {
  coop::sim::WorldConfig c;
  c.seed = o.seed;
  c.ideal_kinematics = o.ideal_kinematics;
  if (!o.noise) {
    c.sensors = c.sensors.without_noise();
  }
  c.sensors.camera.enabled = false;
  c.sensors.imu.enabled = false;
  c.sensors.altimeter.enabled = false;
  c.sensors.velocity.enabled = false;
  c.sensors.ground_truth.enabled = false;
  for (const RobotSpec& r : o.robots) {
    c.ugvs.push_back({r.id, r.feature_m, r.heading_rad});
  }
  c.obstacles = o.obstacles;
  if (o.customize) {
    o.customize(c);
  }
  return c;
}

class UgvWorld {
 public:
  explicit UgvWorld(const UgvWorldOptions& options)
      : options_(options), world_(ugv_world_config(options)) {
    for (const RobotSpec& r : options.robots) {
      DriverConfig c;
      c.robot_id = r.id;
      c.initial_heading_rad = r.heading_rad;
      c.oa_policy = options.oa_policy;
      drivers_.emplace_back(c);
    }
    steps_per_control_ = static_cast<std::uint64_t>(std::llround(1000.0 / options.control_hz));
  }

  /// Runs `duration_s`. `command(t, index, c)` fills robot `index`'s command (return false to
  /// send none); `observe` sees every control step.
  void run(double duration_s,
           const std::function<bool(double, std::size_t, VelocityCommand&)>& command,
           const std::function<void(const UgvSample&)>& observe = {}) {
    const auto steps = static_cast<std::uint64_t>(std::llround(duration_s * 1000.0));
    for (std::uint64_t k = 0; k < steps; ++k) {
      const coop::sim::StepOutput& out = world_.step();
      for (std::size_t i = 0; i < drivers_.size(); ++i) {
        feed(i, out.ugvs[i]);
      }
      if (world_.steps() % steps_per_control_ != 0) {
        continue;
      }
      const double t = world_.sim_time_s();
      for (std::size_t i = 0; i < drivers_.size(); ++i) {
        Driver& d = drivers_[i];
        VelocityCommand c;
        c.stamp_s = t;
        c.robot_id = d.config().robot_id;
        if (command && command(t, i, c)) {
          d.set_command(c);
        }
        const DriverOutput& o = d.step(t);
        if (options_.ideal_kinematics) {
          world_.set_ugv_velocity_command({c.robot_id, t, o.feature_velocity_m_s, 0.0});
        } else {
          world_.set_wheel_command(
              {c.robot_id, t, o.drive.wheels.left_rad_s, o.drive.wheels.right_rad_s});
        }
        if (observe) {
          observe({t, i, &o});
        }
      }
    }
  }

  coop::sim::World& world() { return world_; }
  Driver& driver(std::size_t i = 0) { return drivers_[i]; }
  /// Clearance of robot `i`'s disc to the nearest obstacle surface (truth), m.
  double obstacle_clearance_m(std::size_t i = 0) const {
    double best = 1e9;
    const Eigen::Vector2d axle = world_.ugv_states()[i].axle_position_m;
    for (const coop::sim::Circle& c : world_.config().obstacles) {
      best = std::min(
          best, (axle - c.center_m).norm() - c.radius_m - world_.config().ugv_params.body_radius_m);
    }
    return best;
  }

  bool drop_encoders = false;
  bool drop_scans = false;

 private:
  void feed(std::size_t i, const coop::sim::UgvOutput& u) {
    Driver& d = drivers_[i];
    if (u.encoders.fresh && !drop_encoders) {
      const coop::sim::WheelEncoders& e = u.encoders.sample;
      d.set_encoders({e.sim_time_s, e.robot_id, e.left_angle_rad, e.right_angle_rad,
                      e.left_rate_rad_s, e.right_rate_rad_s});
    }
    if (u.scan.fresh && !drop_scans) {
      const coop::sim::LaserScan& s = u.scan.sample;
      ScanView v;
      v.stamp_s = s.sim_time_s;
      v.robot_id = s.robot_id;
      v.angle_min_rad = s.angle_min_rad;
      v.angle_increment_rad = s.angle_increment_rad;
      v.range_min_m = s.range_min_m;
      v.range_max_m = s.range_max_m;
      v.ranges_m = s.ranges_m.data();
      v.count = s.ranges_m.size();
      d.set_scan(v);
    }
  }

  UgvWorldOptions options_;
  coop::sim::World world_;
  std::vector<Driver> drivers_;
  std::uint64_t steps_per_control_ = 10;
};

}  // namespace coop::ugv::testing
