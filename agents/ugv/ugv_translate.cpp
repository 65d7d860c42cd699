#include "ugv_translate.hpp"

namespace coop::ugv {

VelocityCommand from_idl(const coop::UgvVelocityCommand& m) {
  VelocityCommand c;
  c.stamp_s = m.header().sim_time_s();
  c.robot_id = m.robot_id();
  c.velocity_m_s = Eigen::Vector2d(m.velocity_m_s().x(), m.velocity_m_s().y());
  c.valid_for_s = m.valid_for_s();
  return c;
}

EncoderSample from_idl(const coop::WheelEncoders& m) {
  return {m.header().sim_time_s(), m.robot_id(),        m.left_angle_rad(),
          m.right_angle_rad(),     m.left_rate_rad_s(), m.right_rate_rad_s()};
}

ScanView from_idl(const coop::LaserScan& m) {
  ScanView s;
  s.stamp_s = m.header().sim_time_s();
  s.robot_id = m.robot_id();
  s.angle_min_rad = m.angle_min_rad();
  s.angle_increment_rad = m.angle_increment_rad();
  s.range_min_m = m.range_min_m();
  s.range_max_m = m.range_max_m();
  s.ranges_m = m.ranges_m().data();
  s.count = m.ranges_m().size();
  return s;
}

void to_idl(const WheelSpeeds& wheels, std::uint32_t id, double stamp_s,
            coop::WheelSpeedCommand& out) {
  out.header().sim_time_s(stamp_s);
  out.robot_id(id);
  out.left_rad_s(wheels.left_rad_s);
  out.right_rad_s(wheels.right_rad_s);
}

void to_idl(const Eigen::Vector2d& feature_velocity_m_s, std::uint32_t id, double stamp_s,
            coop::UgvVelocityCommand& out) {
  out.header().sim_time_s(stamp_s);
  out.robot_id(id);
  out.velocity_m_s().x(feature_velocity_m_s.x());
  out.velocity_m_s().y(feature_velocity_m_s.y());
  out.valid_for_s(0.0);
}

void to_idl(const OdometryEstimate& odometry, std::uint32_t id, coop::Odometry& out) {
  out.header().sim_time_s(odometry.stamp_s);
  out.robot_id(id);
  out.x_m(odometry.feature_m.x());
  out.y_m(odometry.feature_m.y());
  out.heading_rad(odometry.heading_rad);
  out.linear_m_s(odometry.linear_m_s);
  out.angular_rad_s(odometry.angular_rad_s);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      out.covariance()[static_cast<std::size_t>(3 * r + c)] = odometry.covariance(r, c);
    }
  }
}

void to_idl(const DriverOutput& out, std::uint32_t id, double stamp_s,
            coop::ObstacleAvoidance& msg) {
  msg.header().sim_time_s(stamp_s);
  msg.robot_id(id);
  msg.v_oa_m_s().x(out.oa.v_oa_m_s.x());
  msg.v_oa_m_s().y(out.oa.v_oa_m_s.y());
  msg.norm_m_s(out.oa.norm_m_s);
  msg.active(out.oa.active);
  msg.min_clearance_m(out.min_clearance_m);
}

}  // namespace coop::ugv
