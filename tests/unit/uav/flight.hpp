/// @file
/// Closes the loop around coop::uav::Autopilot with the simulator's World (quadrotor 6-DOF,
/// rotor dynamics, wind and the sensor models, 1 kHz physics), as the coop_sim process would:
/// sensor samples are fed as the World emits them, the autopilot steps at its control rate and
/// its rotor command reaches the World at the next physics step (or, with `tick_hz`, at the next
/// tick boundary, the granularity at which coop_sim applies commands).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "autopilot.hpp"
#include "coop/sim/world.hpp"

namespace coop::uav::testing {

struct FlightOptions {
  double control_hz = 250.0;  ///< autopilot step rate
  double tick_hz = 0.0;       ///< > 0: commands reach the World only at these tick boundaries
  bool noise = false;         ///< default (realistic) sensor noise, else ideal sensors
  coop::sim::WindConfig wind;
  std::uint64_t seed = 1;
  Eigen::Vector3d start_m = Eigen::Vector3d(0.0, 0.0, 1.5);
  std::function<void(coop::sim::WorldConfig&)> customize;  ///< last word on the World's config
};

/// Everything the observer sees after each control step.
struct FlightSample {
  double t_s = 0.0;
  const coop::sim::QuadrotorState* truth = nullptr;
  const AutopilotOutput* output = nullptr;
};

inline coop::sim::WorldConfig flight_world(const FlightOptions& o) {
  coop::sim::WorldConfig c;
  c.seed = o.seed;
  c.uav.position_m = o.start_m;
  c.wind = o.wind;
  if (!o.noise) {
    c.sensors = c.sensors.without_noise();
  }
  c.sensors.camera.enabled = false;
  c.sensors.laser.enabled = false;
  c.sensors.encoders.enabled = false;
  c.sensors.ground_truth.enabled = false;
  if (o.customize) {
    o.customize(c);
  }
  return c;
}

class Flight {
 public:
  explicit Flight(const FlightOptions& options, const AutopilotConfig& config = {})
      : options_(options), world_(flight_world(options)), autopilot_(config) {
    steps_per_control_ = static_cast<std::uint64_t>(std::llround(1000.0 / options.control_hz));
    steps_per_tick_ = options.tick_hz > 0.0
                          ? static_cast<std::uint64_t>(std::llround(1000.0 / options.tick_hz))
                          : 1;
  }

  /// Runs `duration_s` of sim time. `command(t, c)` fills the command sent before each control
  /// step (return false to send none); `observe` sees each control step.
  void run(double duration_s, const std::function<bool(double, VelocityCommand&)>& command,
           const std::function<void(const FlightSample&)>& observe = {}) {
    const auto steps = static_cast<std::uint64_t>(std::llround(duration_s * 1000.0));
    for (std::uint64_t k = 0; k < steps; ++k) {
      if (pending_ && world_.steps() % steps_per_tick_ == 0) {
        world_.set_rotor_command(pending_command_);
        pending_ = false;
      }
      const coop::sim::StepOutput& out = world_.step();
      integrated_velocity_error_m_ +=
          (held_velocity_m_s_ - world_.uav_state().velocity_m_s) * world_.step_s();
      feed(out);
      if (world_.steps() % steps_per_control_ == 0) {
        const double t = world_.sim_time_s();
        VelocityCommand c;
        c.stamp_s = t;
        if (command && command(t, c)) {
          autopilot_.set_command(c);
        }
        const AutopilotOutput& o = autopilot_.step(t);
        if (o.valid) {
          pending_command_.stamp_s = t;
          pending_command_.rotor_speed_rad_s = o.rotor_speed_rad_s;
          pending_ = true;
        }
        if (observe) {
          observe({t, &world_.uav_state(), &o});
        }
      }
    }
  }

  coop::sim::World& world() { return world_; }
  /// Integral of (velocity the autopilot holds - true velocity) since the start, W, m: the
  /// position error that the velocity sensor alone puts in any velocity-hold loop.
  const Eigen::Vector3d& integrated_velocity_error_m() const {
    return integrated_velocity_error_m_;
  }
  Autopilot& autopilot() { return autopilot_; }

  /// Suppresses the named sensor's samples (to make it go stale).
  bool drop_imu = false;
  bool drop_velocity = false;
  bool drop_altimeter = false;

 private:
  void feed(const coop::sim::StepOutput& out) {
    if (out.imu.fresh && !drop_imu) {
      ImuSample s;
      s.stamp_s = out.imu.sample.sim_time_s;
      s.attitude = out.imu.sample.attitude;
      s.angular_velocity_rad_s = out.imu.sample.angular_velocity_rad_s;
      autopilot_.set_imu(s);
    }
    if (out.velocity.fresh && !drop_velocity) {
      autopilot_.set_velocity({out.velocity.sample.sim_time_s, out.velocity.sample.velocity_m_s});
      held_velocity_m_s_ = out.velocity.sample.velocity_m_s;
    }
    if (out.altimeter.fresh && !drop_altimeter) {
      autopilot_.set_altimeter({out.altimeter.sample.sim_time_s, out.altimeter.sample.height_m});
    }
  }

  FlightOptions options_;
  coop::sim::World world_;
  Autopilot autopilot_;
  std::uint64_t steps_per_control_ = 4;
  std::uint64_t steps_per_tick_ = 1;
  Eigen::Vector3d held_velocity_m_s_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d integrated_velocity_error_m_ = Eigen::Vector3d::Zero();
  coop::sim::RotorCommand pending_command_;
  bool pending_ = false;
};

/// Tilt of an attitude: angle between z_B and z_W, rad.
inline double tilt_rad(const Eigen::Quaterniond& q) {
  return std::acos(std::clamp(q.toRotationMatrix()(2, 2), -1.0, 1.0));
}

}  // namespace coop::uav::testing
