#include "driver.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace coop::ugv {
namespace {

void check_positive(const char* field, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream s;
    s << "DriverConfig." << field << ": must be finite and > 0 (got " << v << ")";
    throw std::invalid_argument(s.str());
  }
}

Eigen::Vector2d rotate(double angle_rad, const Eigen::Vector2d& v) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

const DriverConfig& validated(const DriverConfig& config) {
  validate(config);
  return config;
}

}  // namespace

void validate(const DriverConfig& c) {
  if (!std::isfinite(c.initial_heading_rad)) {
    throw std::invalid_argument("DriverConfig.initial_heading_rad: must be finite");
  }
  validate(c.drive);
  validate(c.odometry);
  validate(c.oa);
  check_positive("command_timeout_s", c.command_timeout_s);
  check_positive("encoder_timeout_s", c.encoder_timeout_s);
  check_positive("scan_timeout_s", c.scan_timeout_s);
  check_positive("bounds.max_command_speed_m_s", c.bounds.max_command_speed_m_s);
  check_positive("bounds.max_command_valid_for_s", c.bounds.max_command_valid_for_s);
  check_positive("bounds.max_command_lead_s", c.bounds.max_command_lead_s);
  if (c.bounds.max_scan_rays == 0) {
    throw std::invalid_argument("DriverConfig.bounds.max_scan_rays: must be > 0");
  }
  make_oa_policy(c.oa_policy, c.oa);  // throws for an unknown name
}

const char* to_string(DriverMode mode) {
  switch (mode) {
    case DriverMode::kWaitingForEncoders:
      return "waiting for the wheel encoders: stopped";
    case DriverMode::kTracking:
      return "tracking";
    case DriverMode::kStoppedNoCommand:
      return "no velocity command yet: stopped";
    case DriverMode::kStoppedStaleCommand:
      return "velocity command stale: stopped";
    case DriverMode::kStoppedStaleEncoders:
      return "wheel encoders stale: stopped";
  }
  return "?";
}

Driver::Driver(const DriverConfig& config)
    : config_(validated(config)),
      policy_(make_oa_policy(config_.oa_policy, config_.oa)),
      odometry_(config_.drive, config_.odometry) {}

InputResult Driver::set_command(const VelocityCommand& c) {
  if (c.robot_id != config_.robot_id) {
    return InputResult::kOtherRobot;
  }
  InputResult r = InputResult::kAccepted;
  if (!std::isfinite(c.stamp_s) || !c.velocity_m_s.allFinite() || !std::isfinite(c.valid_for_s)) {
    r = InputResult::kNonFinite;
  } else if (c.velocity_m_s.norm() > config_.bounds.max_command_speed_m_s || c.valid_for_s < 0.0 ||
             c.valid_for_s > config_.bounds.max_command_valid_for_s ||
             (has_now_ && c.stamp_s > now_s_ + config_.bounds.max_command_lead_s)) {
    r = InputResult::kOutOfRange;
  } else if (has_command_ && c.stamp_s < command_.stamp_s) {
    r = InputResult::kOutOfOrder;
  }
  if (r != InputResult::kAccepted) {
    ++rejected_.command;
    return r;
  }
  command_ = c;
  has_command_ = true;
  return r;
}

InputResult Driver::set_encoders(const EncoderSample& s) {
  if (s.robot_id != config_.robot_id) {
    return InputResult::kOtherRobot;
  }
  const InputResult r = odometry_.update(s);
  if (r != InputResult::kAccepted) {
    ++rejected_.encoders;
  }
  return r;
}

InputResult Driver::set_scan(const ScanView& s) {
  if (s.robot_id != config_.robot_id) {
    return InputResult::kOtherRobot;
  }
  InputResult r = check_scan(s, config_.bounds.max_scan_rays);
  if (r == InputResult::kAccepted && has_scan_ && s.stamp_s < scan_stamp_s_) {
    r = InputResult::kOutOfOrder;
  }
  if (r != InputResult::kAccepted) {
    ++rejected_.scan;
    return r;
  }
  has_scan_ = true;
  scan_stamp_s_ = s.stamp_s;
  scan_range_max_m_ = s.range_max_m;
  const ClosestReturn closest = closest_return(s);
  obstacle_seen_ = closest.found;
  if (closest.found) {
    // Pin the return in the odometry frame (pose of the latest encoder sample, 10 ms at most
    // from the scan at the default rates).
    const OdometryEstimate& odo = odometry_.estimate();
    obstacle_odom_m_ = odo.axle_m + rotate(odo.heading_rad + closest.bearing_rad,
                                           Eigen::Vector2d(closest.range_m, 0.0));
  }
  return r;
}

const DriverOutput& Driver::step(double now_s) {
  has_now_ = true;
  now_s_ = now_s;
  DriverOutput& out = output_;
  const OdometryEstimate& odo = odometry_.estimate();
  const double validity_s =
      command_.valid_for_s > 0.0 ? command_.valid_for_s : config_.command_timeout_s;
  out.command_fresh = command_stale_.update(has_command_ && now_s - command_.stamp_s <= validity_s);
  out.encoders_fresh = encoder_stale_.update(odometry_.initialized() &&
                                             now_s - odo.stamp_s <= config_.encoder_timeout_s);
  out.scan_fresh = scan_stale_.update(has_scan_ && now_s - scan_stamp_s_ <= config_.scan_timeout_s);
  out.odometry_new = odometry_.samples() != odometry_published_;
  odometry_published_ = odometry_.samples();

  // Heading in W, extrapolated from the latest encoder sample by its yaw rate.
  const double since_s =
      out.encoders_fresh ? std::clamp(now_s - odo.stamp_s, 0.0, config_.encoder_timeout_s) : 0.0;
  out.heading_rad =
      wrap_angle_rad(config_.initial_heading_rad + odo.heading_rad + odo.angular_rad_s * since_s);

  ObstacleView view;
  if (out.scan_fresh && obstacle_seen_) {
    view.seen = true;
    view.offset_m = rotate(config_.initial_heading_rad, obstacle_odom_m_ - odo.axle_m);
    view.clearance_m = view.offset_m.norm() - config_.oa.robot_radius_m;
    out.min_clearance_m = view.clearance_m;
  } else if (out.scan_fresh) {
    out.min_clearance_m = scan_range_max_m_ - config_.oa.robot_radius_m;
  } else {
    out.min_clearance_m = -1.0;
  }

  if (!odometry_.initialized()) {
    out.mode = DriverMode::kWaitingForEncoders;
  } else if (!out.encoders_fresh) {
    out.mode = DriverMode::kStoppedStaleEncoders;
  } else if (!out.command_fresh) {
    out.mode = has_command_ ? DriverMode::kStoppedStaleCommand : DriverMode::kStoppedNoCommand;
  } else {
    out.mode = DriverMode::kTracking;
  }

  if (out.mode == DriverMode::kTracking) {
    out.command_m_s = command_.velocity_m_s;
    if (out.scan_fresh) {
      out.oa = policy_->compute(view, out.command_m_s);
    } else {
      policy_->reset();  // blind: no avoidance (the agent reports itself degraded)
      out.oa = OaResult{};
    }
  } else {
    policy_->reset();
    out.command_m_s.setZero();
    out.oa = OaResult{};
  }
  out.feature_velocity_m_s = out.command_m_s + out.oa.v_oa_m_s;
  out.drive = feature_velocity_to_wheels(config_.drive, out.heading_rad, out.feature_velocity_m_s);
  return out;
}

}  // namespace coop::ugv
