#include "autopilot.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace coop::uav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxStepS = 0.05;
constexpr int kHeightInitSamples = 25;     // 0.5 s of the altimeter at 50 Hz
constexpr int kStartVelocitySamples = 10;  // 0.2 s of the velocity sensor at 50 Hz

bool finite(double v) { return std::isfinite(v); }
bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

[[noreturn]] void fail(const std::string& field, const std::string& rule, const std::string& got) {
  throw std::invalid_argument("AutopilotConfig." + field + ": " + rule + " (got " + got + ")");
}

std::string text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string text(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

void check_positive(const std::string& field, double v) {
  if (!finite(v) || v <= 0.0) {
    fail(field, "must be finite and > 0", text(v));
  }
}

void check_non_negative(const std::string& field, double v) {
  if (!finite(v) || v < 0.0) {
    fail(field, "must be finite and >= 0", text(v));
  }
}

void check_positive(const std::string& field, const Eigen::Vector3d& v) {
  if (!finite(v) || (v.array() <= 0.0).any()) {
    fail(field, "every component must be finite and > 0", text(v));
  }
}

void check_non_negative(const std::string& field, const Eigen::Vector3d& v) {
  if (!finite(v) || (v.array() < 0.0).any()) {
    fail(field, "every component must be finite and >= 0", text(v));
  }
}

void check_range(const std::string& field, double v, double lo, double hi) {
  if (!finite(v) || v < lo || v > hi) {
    fail(field, "must be in [" + text(lo) + ", " + text(hi) + "]", text(v));
  }
}

/// Keeps the horizontal part of `v` within `max_norm`; returns true if it had to cut.
bool clamp_horizontal(Eigen::Vector3d& v, double max_norm) {
  const double n = v.head<2>().norm();
  if (n > max_norm) {
    v.head<2>() *= max_norm / n;
    return true;
  }
  return false;
}

bool stale(bool has, double stamp_s, double now_s, double timeout_s) {
  return !has || now_s - stamp_s > timeout_s;
}

}  // namespace

double wrap_angle_rad(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);
  if (wrapped <= -kPi) {
    wrapped += 2.0 * kPi;
  }
  return wrapped;
}

double yaw_of(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

void validate(const AutopilotConfig& c) {
  const AirframeParams& a = c.airframe;
  check_positive("airframe.mass_kg", a.mass_kg);
  check_positive("airframe.inertia_kg_m2", a.inertia_kg_m2);
  check_positive("airframe.arm_length_m", a.arm_length_m);
  check_positive("airframe.thrust_coefficient_n_s2", a.thrust_coefficient_n_s2);
  check_positive("airframe.torque_coefficient_n_m_s2", a.torque_coefficient_n_m_s2);
  check_positive("airframe.max_rotor_speed_rad_s", a.max_rotor_speed_rad_s);
  check_range("airframe.min_rotor_speed_rad_s", a.min_rotor_speed_rad_s, 0.0,
              0.5 * a.max_rotor_speed_rad_s);
  check_non_negative("airframe.linear_drag_n_s_m", a.linear_drag_n_s_m);
  check_positive("airframe.gravity_m_s2", a.gravity_m_s2);

  const AutopilotGains& g = c.gains;
  check_positive("gains.velocity_p_1_s", g.velocity_p_1_s);
  check_non_negative("gains.velocity_i_1_s2", g.velocity_i_1_s2);
  check_non_negative("gains.height_p_1_s", g.height_p_1_s);
  check_non_negative("gains.position_p_1_s", g.position_p_1_s);
  check_range("gains.reference_bandwidth_rad_s", g.reference_bandwidth_rad_s, 0.1, 50.0);
  check_non_negative("gains.feedforward_lead_s", g.feedforward_lead_s);
  if (g.feedforward_lead_s.maxCoeff() > 1.0) {
    fail("gains.feedforward_lead_s", "every component must be <= 1 s", text(g.feedforward_lead_s));
  }
  check_positive("gains.attitude_p_1_s", g.attitude_p_1_s);
  check_positive("gains.rate_p_1_s", g.rate_p_1_s);

  const AutopilotLimits& l = c.limits;
  check_range("limits.max_tilt_rad", l.max_tilt_rad, 1e-3, 80.0 * kPi / 180.0);
  check_positive("limits.max_horizontal_speed_m_s", l.max_horizontal_speed_m_s);
  check_positive("limits.max_vertical_speed_m_s", l.max_vertical_speed_m_s);
  check_positive("limits.max_yaw_rate_rad_s", l.max_yaw_rate_rad_s);
  check_positive("limits.max_reference_acceleration_m_s2", l.max_reference_acceleration_m_s2);
  check_range("limits.min_thrust_fraction", l.min_thrust_fraction, 0.0, 0.5);
  check_range("limits.max_thrust_fraction", l.max_thrust_fraction, 0.1, 1.0);
  if (!(l.max_thrust_fraction > l.min_thrust_fraction)) {
    fail("limits.max_thrust_fraction", "must be > limits.min_thrust_fraction",
         text(l.max_thrust_fraction));
  }
  check_range("limits.min_vertical_acceleration_fraction", l.min_vertical_acceleration_fraction,
              0.05, 1.0);
  check_positive("limits.max_rate_rad_s", l.max_rate_rad_s);
  check_non_negative("limits.max_velocity_integral_m_s2", l.max_velocity_integral_m_s2);
  check_positive("limits.max_height_error_m", l.max_height_error_m);
  check_positive("limits.max_position_error_m", l.max_position_error_m);
  check_positive("limits.max_yaw_error_rad", l.max_yaw_error_rad);

  const double max_thrust_n = l.max_thrust_fraction * 4.0 * a.thrust_coefficient_n_s2 *
                              a.max_rotor_speed_rad_s * a.max_rotor_speed_rad_s;
  const double weight_n = a.mass_kg * a.gravity_m_s2;
  if (!(max_thrust_n > 1.2 * weight_n)) {
    fail("limits.max_thrust_fraction",
         "the thrust limit must exceed 1.2 x the weight (" + text(weight_n) + " N)",
         text(max_thrust_n) + " N");
  }
  const double min_thrust_n = l.min_thrust_fraction * 4.0 * a.thrust_coefficient_n_s2 *
                              a.max_rotor_speed_rad_s * a.max_rotor_speed_rad_s;
  if (!(min_thrust_n < l.min_vertical_acceleration_fraction * weight_n)) {
    fail("limits.min_thrust_fraction",
         "the thrust floor must stay below min_vertical_acceleration_fraction x the weight",
         text(min_thrust_n) + " N");
  }

  check_positive("timeouts.command_s", c.timeouts.command_s);
  check_positive("timeouts.imu_s", c.timeouts.imu_s);
  check_positive("timeouts.velocity_s", c.timeouts.velocity_s);
  check_positive("timeouts.altimeter_s", c.timeouts.altimeter_s);

  const InputBounds& b = c.bounds;
  check_positive("bounds.max_command_speed_m_s", b.max_command_speed_m_s);
  check_positive("bounds.max_command_yaw_rate_rad_s", b.max_command_yaw_rate_rad_s);
  check_positive("bounds.max_command_valid_for_s", b.max_command_valid_for_s);
  check_positive("bounds.max_command_lead_s", b.max_command_lead_s);
  check_positive("bounds.max_speed_m_s", b.max_speed_m_s);
  check_positive("bounds.max_angular_rate_rad_s", b.max_angular_rate_rad_s);
  check_range("bounds.max_quaternion_norm_error", b.max_quaternion_norm_error, 1e-6, 0.5);
  check_positive("bounds.max_height_m", b.max_height_m);
}

const char* to_string(InputResult result) {
  switch (result) {
    case InputResult::kAccepted:
      return "accepted";
    case InputResult::kNonFinite:
      return "non-finite";
    case InputResult::kOutOfRange:
      return "out of range";
    case InputResult::kOutOfOrder:
      return "out of order";
  }
  return "?";
}

const char* to_string(AutopilotMode mode) {
  switch (mode) {
    case AutopilotMode::kWaitingForSensors:
      return "waiting for IMU and velocity sensor";
    case AutopilotMode::kTracking:
      return "tracking";
    case AutopilotMode::kHoverNoCommand:
      return "no velocity command yet: hovering";
    case AutopilotMode::kHoverStaleCommand:
      return "velocity command stale: hovering";
    case AutopilotMode::kHoldNoVelocity:
      return "velocity sensor stale: holding attitude and thrust";
    case AutopilotMode::kOpenLoopNoImu:
      return "IMU stale: open-loop hover thrust";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// CommandGate

CommandGate::CommandGate(const AutopilotLimits& limits, const AutopilotTimeouts& timeouts,
                         const InputBounds& bounds)
    : limits_(limits), timeouts_(timeouts), bounds_(bounds) {}

InputResult CommandGate::set(const VelocityCommand& c) {
  if (!finite(c.stamp_s) || !finite(c.velocity_m_s) || !finite(c.yaw_rate_rad_s) ||
      !finite(c.valid_for_s)) {
    return InputResult::kNonFinite;
  }
  if (c.velocity_m_s.norm() > bounds_.max_command_speed_m_s ||
      std::abs(c.yaw_rate_rad_s) > bounds_.max_command_yaw_rate_rad_s || c.valid_for_s < 0.0 ||
      c.valid_for_s > bounds_.max_command_valid_for_s ||
      (has_now_ && c.stamp_s > now_s_ + bounds_.max_command_lead_s)) {
    return InputResult::kOutOfRange;
  }
  if (has_command_ && c.stamp_s < command_.stamp_s) {
    return InputResult::kOutOfOrder;
  }
  command_ = c;
  has_command_ = true;
  return InputResult::kAccepted;
}

bool CommandGate::fresh(double now_s) const {
  if (!has_command_) {
    return false;
  }
  const double validity_s = command_.valid_for_s > 0.0 ? command_.valid_for_s : timeouts_.command_s;
  return now_s - command_.stamp_s <= validity_s;
}

bool CommandGate::update(double now_s) {
  has_now_ = true;
  now_s_ = now_s;
  const bool is_fresh = fresh(now_s);
  if (was_fresh_ && !is_fresh) {
    ++stale_events_;
  }
  was_fresh_ = is_fresh;
  return is_fresh;
}

Eigen::Vector3d CommandGate::clamped_velocity_m_s() const {
  Eigen::Vector3d v = command_.velocity_m_s;
  clamp_horizontal(v, limits_.max_horizontal_speed_m_s);
  v.z() = std::clamp(v.z(), -limits_.max_vertical_speed_m_s, limits_.max_vertical_speed_m_s);
  return v;
}

double CommandGate::clamped_yaw_rate_rad_s() const {
  return std::clamp(command_.yaw_rate_rad_s, -limits_.max_yaw_rate_rad_s,
                    limits_.max_yaw_rate_rad_s);
}

// ---------------------------------------------------------------------------------------------
// Autopilot

namespace {
const AutopilotConfig& validated(const AutopilotConfig& config) {
  validate(config);
  return config;
}
}  // namespace

Autopilot::Autopilot(const AutopilotConfig& config)
    : config_(validated(config)),
      mixer_(config_.airframe),
      gate_(config_.limits, config_.timeouts, config_.bounds),
      max_thrust_n_(config_.limits.max_thrust_fraction * mixer_.max_total_thrust_n()),
      min_thrust_n_(config_.limits.min_thrust_fraction * mixer_.max_total_thrust_n()) {}

std::uint64_t Autopilot::stale_events() const {
  return gate_.stale_events() + imu_fresh_.stale_events + velocity_fresh_.stale_events +
         altimeter_fresh_.stale_events;
}

InputResult Autopilot::set_imu(const ImuSample& s) {
  const Eigen::Quaterniond& q = s.attitude;
  InputResult r = InputResult::kAccepted;
  if (!finite(s.stamp_s) || !finite(q.w()) || !finite(q.x()) || !finite(q.y()) || !finite(q.z()) ||
      !finite(s.angular_velocity_rad_s)) {
    r = InputResult::kNonFinite;
  } else if (std::abs(q.norm() - 1.0) > config_.bounds.max_quaternion_norm_error ||
             s.angular_velocity_rad_s.cwiseAbs().maxCoeff() >
                 config_.bounds.max_angular_rate_rad_s) {
    r = InputResult::kOutOfRange;
  } else if (has_imu_ && s.stamp_s < imu_.stamp_s) {
    r = InputResult::kOutOfOrder;
  }
  if (r != InputResult::kAccepted) {
    ++rejected_.imu;
    return r;
  }
  imu_ = s;
  imu_.attitude.normalize();
  has_imu_ = true;
  return r;
}

InputResult Autopilot::set_velocity(const VelocitySample& s) {
  InputResult r = InputResult::kAccepted;
  if (!finite(s.stamp_s) || !finite(s.velocity_m_s)) {
    r = InputResult::kNonFinite;
  } else if (s.velocity_m_s.norm() > config_.bounds.max_speed_m_s) {
    r = InputResult::kOutOfRange;
  } else if (has_velocity_ && s.stamp_s < velocity_.stamp_s) {
    r = InputResult::kOutOfOrder;
  }
  if (r != InputResult::kAccepted) {
    ++rejected_.velocity;
    return r;
  }
  velocity_ = s;
  has_velocity_ = true;
  return r;
}

InputResult Autopilot::set_altimeter(const AltimeterSample& s) {
  InputResult r = InputResult::kAccepted;
  if (!finite(s.stamp_s) || !finite(s.height_m)) {
    r = InputResult::kNonFinite;
  } else if (s.height_m < 0.0 || s.height_m > config_.bounds.max_height_m) {
    r = InputResult::kOutOfRange;
  } else if (has_altimeter_ && s.stamp_s < altimeter_.stamp_s) {
    r = InputResult::kOutOfOrder;
  }
  if (r != InputResult::kAccepted) {
    ++rejected_.altimeter;
    return r;
  }
  altimeter_ = s;
  has_altimeter_ = true;
  return r;
}

InputResult Autopilot::set_command(const VelocityCommand& command) {
  const InputResult r = gate_.set(command);
  if (r != InputResult::kAccepted) {
    ++rejected_.command;
  }
  return r;
}

const AutopilotOutput& Autopilot::step(double now_s) {
  AutopilotOutput& out = output_;
  const double dt_s = initialized_ ? std::clamp(now_s - last_step_s_, 0.0, kMaxStepS) : 0.0;
  last_step_s_ = std::max(last_step_s_, now_s);

  const AutopilotTimeouts& to = config_.timeouts;
  out.command_fresh = gate_.update(now_s);
  out.imu_fresh = imu_fresh_.update(!stale(has_imu_, imu_.stamp_s, now_s, to.imu_s));
  out.velocity_fresh =
      velocity_fresh_.update(!stale(has_velocity_, velocity_.stamp_s, now_s, to.velocity_s));
  out.altimeter_fresh =
      altimeter_fresh_.update(!stale(has_altimeter_, altimeter_.stamp_s, now_s, to.altimeter_s));
  out.tilt_limited = false;
  out.thrust_limited = false;
  out.rate_limited = false;
  out.mixer = MixerResult{};

  if (!has_imu_ || !has_velocity_) {
    out.valid = false;
    out.mode = AutopilotMode::kWaitingForSensors;
    return out;
  }
  if (!initialized_) {
    reference_velocity_m_s_ = velocity_.velocity_m_s;
    reference_accel_m_s2_.setZero();
    start_velocity_samples_ = 1;
    start_velocity_stamp_s_ = velocity_.stamp_s;
    yaw_ref_rad_ = yaw_of(imu_.attitude);
    integral_m_s2_.setZero();
    initialized_ = true;
  }
  out.valid = true;

  double yaw_rate_rad_s = 0.0;
  if (out.command_fresh) {
    out.velocity_target_m_s = gate_.clamped_velocity_m_s();
    yaw_rate_rad_s = gate_.clamped_yaw_rate_rad_s();
    out.mode = AutopilotMode::kTracking;
  } else {
    out.velocity_target_m_s.setZero();
    out.mode =
        gate_.has_command() ? AutopilotMode::kHoverStaleCommand : AutopilotMode::kHoverNoCommand;
  }

  const Eigen::Matrix3d R = imu_.attitude.toRotationMatrix();
  const double g = config_.airframe.gravity_m_s2;
  const double m = config_.airframe.mass_kg;
  if (!out.imu_fresh) {
    // No attitude feedback: equal rotor speeds at the hover thrust (plus the vertical integral).
    out.mode = AutopilotMode::kOpenLoopNoImu;
    out.thrust_n = std::clamp(m * (g + integral_m_s2_.z()), min_thrust_n_, max_thrust_n_);
    out.torque_n_m.setZero();
    out.rate_setpoint_rad_s.setZero();
    out.acceleration_m_s2 = Eigen::Vector3d(0.0, 0.0, out.thrust_n / m);
    out.attitude_setpoint =
        Eigen::Quaterniond(Eigen::AngleAxisd(yaw_of(imu_.attitude), Eigen::Vector3d::UnitZ()));
    out.tilt_setpoint_rad = 0.0;
    height_ref_valid_ = false;
    position_ref_valid_ = false;
    out.position_error_m.setZero();
    out.rotor_speed_rad_s = mixer_.mix(out.thrust_n, out.torque_n_m, &out.mixer);
    return out;
  }

  // Reference model: critically damped second order toward the target, acceleration-limited
  // (semi-implicit Euler); its acceleration is fed forward. At start-up it holds the mean of the
  // first kStartVelocitySamples velocity samples (one sample's noise would otherwise set where
  // the position and height references come to rest).
  const Eigen::Vector3d previous_accel = reference_accel_m_s2_;
  if (start_velocity_samples_ < kStartVelocitySamples) {
    if (out.velocity_fresh && velocity_.stamp_s != start_velocity_stamp_s_) {
      ++start_velocity_samples_;
      start_velocity_stamp_s_ = velocity_.stamp_s;
      reference_velocity_m_s_ += (velocity_.velocity_m_s - reference_velocity_m_s_) /
                                 static_cast<double>(start_velocity_samples_);
    }
  } else {
    const double w = config_.gains.reference_bandwidth_rad_s;
    const Eigen::Vector3d jerk_m_s3 = w * w * (out.velocity_target_m_s - reference_velocity_m_s_) -
                                      2.0 * w * reference_accel_m_s2_;
    reference_accel_m_s2_ += jerk_m_s3 * dt_s;
    const double max_ref_accel = config_.limits.max_reference_acceleration_m_s2;
    clamp_horizontal(reference_accel_m_s2_, max_ref_accel);
    reference_accel_m_s2_.z() =
        std::clamp(reference_accel_m_s2_.z(), -max_ref_accel, max_ref_accel);
    reference_velocity_m_s_ += reference_accel_m_s2_ * dt_s;
  }
  // Feed-forward: the reference acceleration, led by the attitude loop's lag (the jerk actually
  // realized after the acceleration limit).
  Eigen::Vector3d reference_accel_m_s2 = reference_accel_m_s2_;
  if (dt_s > 0.0) {
    reference_accel_m_s2 +=
        config_.gains.feedforward_lead_s.cwiseProduct(reference_accel_m_s2_ - previous_accel) /
        dt_s;
  }
  out.reference_velocity_m_s = reference_velocity_m_s_;
  out.reference_accel_m_s2 = reference_accel_m_s2_;

  // Yaw reference: integrates the yaw-rate command, kept near the measured yaw.
  const double yaw_rad = yaw_of(imu_.attitude);
  yaw_ref_rad_ = wrap_angle_rad(yaw_ref_rad_ + yaw_rate_rad_s * dt_s);
  const double yaw_error = wrap_angle_rad(yaw_ref_rad_ - yaw_rad);
  const double max_yaw_error = config_.limits.max_yaw_error_rad;
  if (std::abs(yaw_error) > max_yaw_error) {
    yaw_ref_rad_ = wrap_angle_rad(yaw_rad + std::copysign(max_yaw_error, yaw_error));
  }

  Eigen::Vector3d accel_m_s2;
  if (out.velocity_fresh) {
    Eigen::Vector3d setpoint = reference_velocity_m_s_;
    double height_error_m = 0.0;
    const bool use_height = out.altimeter_fresh && config_.gains.height_p_1_s > 0.0;
    if (use_height) {
      if (!height_ref_valid_) {
        reference_climb_m_ = 0.0;
        height_offset_m_ = 0.0;
        height_samples_ = 0;
        height_ref_valid_ = true;
      }
      reference_climb_m_ += reference_velocity_m_s_.z() * dt_s;
      if (height_samples_ < kHeightInitSamples && altimeter_.stamp_s != height_stamp_s_) {
        ++height_samples_;
        height_offset_m_ += (altimeter_.height_m - reference_climb_m_ - height_offset_m_) /
                            static_cast<double>(height_samples_);
      }
      height_stamp_s_ = altimeter_.stamp_s;
      const double max_err = config_.limits.max_height_error_m;
      const double err = std::clamp(height_offset_m_ + reference_climb_m_ - altimeter_.height_m,
                                    -max_err, max_err);
      // Anti-windup: keep the reference within max_err of the measurement.
      height_offset_m_ = altimeter_.height_m + err - reference_climb_m_;
      setpoint.z() += config_.gains.height_p_1_s * err;
      height_error_m = err;
    } else {
      height_ref_valid_ = false;
    }
    if (config_.gains.position_p_1_s > 0.0) {
      if (!position_ref_valid_) {
        position_error_m_.setZero();
        position_ref_valid_ = true;
      }
      position_error_m_ +=
          (reference_velocity_m_s_.head<2>() - velocity_.velocity_m_s.head<2>()) * dt_s;
      // Anti-windup: keep the reference within max_position_error_m of the estimate.
      const double max_err = config_.limits.max_position_error_m;
      const double n = position_error_m_.norm();
      if (n > max_err) {
        position_error_m_ *= max_err / n;
      }
      setpoint.head<2>() += config_.gains.position_p_1_s * position_error_m_;
    }
    out.position_error_m = position_error_m_;
    out.velocity_setpoint_m_s = setpoint;
    const Eigen::Vector3d error = setpoint - velocity_.velocity_m_s;
    const Eigen::Vector3d& k_i = config_.gains.velocity_i_1_s2;
    accel_m_s2 =
        config_.gains.velocity_p_1_s.cwiseProduct(error) + integral_m_s2_ + reference_accel_m_s2;
    // Vertically the integral acts on the altimeter's height error instead of the dead-reckoned
    // one (the integral of the vertical velocity error), which random-walks with the velocity
    // sensor's noise: K_i (e_h + K_h integral e_h), the same loop with the altimeter in place.
    accel_m_s2.z() += k_i.z() * height_error_m;
    if (config_.gains.drag_feedforward) {
      accel_m_s2 +=
          R *
          config_.airframe.linear_drag_n_s_m.cwiseProduct(R.transpose() * reference_velocity_m_s_) /
          m;
    }
    accel_m_s2.z() += g;
    const Eigen::Vector3d wanted = accel_m_s2;

    // Limits: vertical first (never free fall, thrust ceiling), then the tilt.
    const double max_accel = max_thrust_n_ / m;
    const double min_vertical = config_.limits.min_vertical_acceleration_fraction * g;
    const double max_vertical = 0.95 * max_accel;
    const bool vertical_high = accel_m_s2.z() > max_vertical;
    const bool vertical_low = accel_m_s2.z() < min_vertical;
    accel_m_s2.z() = std::clamp(accel_m_s2.z(), min_vertical, max_vertical);
    const double max_horizontal =
        std::min(accel_m_s2.z() * std::tan(config_.limits.max_tilt_rad),
                 std::sqrt(std::max(0.0, max_accel * max_accel - accel_m_s2.z() * accel_m_s2.z())));
    out.tilt_limited = clamp_horizontal(accel_m_s2, max_horizontal);
    out.thrust_limited = vertical_high || vertical_low;

    // Integral with conditional anti-windup: no integration that pushes further into a limit.
    Eigen::Vector3d increment = k_i.cwiseProduct(error) * dt_s;
    if (use_height) {
      increment.z() = k_i.z() * config_.gains.height_p_1_s * height_error_m * dt_s;
    }
    if (out.tilt_limited && increment.head<2>().dot(wanted.head<2>()) > 0.0) {
      increment.head<2>().setZero();
    }
    if ((vertical_high && increment.z() > 0.0) || (vertical_low && increment.z() < 0.0)) {
      increment.z() = 0.0;
    }
    const double max_i = config_.limits.max_velocity_integral_m_s2;
    integral_m_s2_ = (integral_m_s2_ + increment).cwiseMax(-max_i).cwiseMin(max_i);
  } else {
    // No velocity feedback: hold the integral terms (the wind and trim estimate), level otherwise.
    out.mode = AutopilotMode::kHoldNoVelocity;
    height_ref_valid_ = false;
    position_ref_valid_ = false;
    out.position_error_m.setZero();
    out.velocity_setpoint_m_s = reference_velocity_m_s_;
    accel_m_s2 = integral_m_s2_;
    accel_m_s2.z() += g;
    accel_m_s2.z() =
        std::max(accel_m_s2.z(), config_.limits.min_vertical_acceleration_fraction * g);
    out.tilt_limited =
        clamp_horizontal(accel_m_s2, accel_m_s2.z() * std::tan(config_.limits.max_tilt_rad));
  }
  out.acceleration_m_s2 = accel_m_s2;
  out.integral_m_s2 = integral_m_s2_;

  // Collective thrust: the wanted acceleration projected on the current body z axis.
  const double thrust_n = m * accel_m_s2.dot(R.col(2));
  out.thrust_n = std::clamp(thrust_n, min_thrust_n_, max_thrust_n_);
  out.thrust_limited = out.thrust_limited || out.thrust_n != thrust_n;

  // Desired attitude: z_B along the acceleration, x_B toward the yaw reference.
  const Eigen::Vector3d z_d = accel_m_s2.normalized();
  const Eigen::Vector3d x_c(std::cos(yaw_ref_rad_), std::sin(yaw_ref_rad_), 0.0);
  const Eigen::Vector3d y_d = z_d.cross(x_c).normalized();
  Eigen::Matrix3d R_d;
  R_d.col(0) = y_d.cross(z_d);
  R_d.col(1) = y_d;
  R_d.col(2) = z_d;
  out.attitude_setpoint = Eigen::Quaterniond(R_d);
  out.tilt_setpoint_rad = std::acos(std::clamp(z_d.z(), -1.0, 1.0));

  attitude_and_rates(R, yaw_rate_rad_s);
  return out;
}

void Autopilot::attitude_and_rates(const Eigen::Matrix3d& R, double yaw_rate_ff_rad_s) {
  AutopilotOutput& out = output_;
  // Attitude error as the body-frame rotation from the current to the desired attitude.
  Eigen::Quaterniond q_e = imu_.attitude.conjugate() * out.attitude_setpoint;
  if (q_e.w() < 0.0) {
    q_e.coeffs() = -q_e.coeffs();
  }
  const Eigen::Vector3d attitude_error = 2.0 * q_e.vec();
  const Eigen::Vector3d rate_ff = R.transpose() * Eigen::Vector3d(0.0, 0.0, yaw_rate_ff_rad_s);
  Eigen::Vector3d rate = config_.gains.attitude_p_1_s.cwiseProduct(attitude_error) + rate_ff;
  const Eigen::Vector3d& max_rate = config_.limits.max_rate_rad_s;
  const Eigen::Vector3d clamped = rate.cwiseMax(-max_rate).cwiseMin(max_rate);
  out.rate_limited = (clamped - rate).cwiseAbs().maxCoeff() > 0.0;
  out.rate_setpoint_rad_s = clamped;

  const Eigen::Vector3d& J = config_.airframe.inertia_kg_m2;
  const Eigen::Vector3d& omega = imu_.angular_velocity_rad_s;
  out.torque_n_m = J.cwiseProduct(config_.gains.rate_p_1_s.cwiseProduct(clamped - omega)) +
                   omega.cross(J.cwiseProduct(omega));
  out.rotor_speed_rad_s = mixer_.mix(out.thrust_n, out.torque_n_m, &out.mixer);
}

}  // namespace coop::uav
