#include "uav_translate.hpp"

namespace coop::uav {

ImuSample from_idl(const coop::Imu& m) {
  ImuSample s;
  s.stamp_s = m.header().sim_time_s();
  const auto& q = m.attitude();
  s.attitude = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());  // not normalized: validated
  const auto& w = m.angular_velocity_rad_s();
  s.angular_velocity_rad_s = Eigen::Vector3d(w.x(), w.y(), w.z());
  return s;
}

VelocitySample from_idl(const coop::VelocitySensor& m) {
  const auto& v = m.velocity_m_s();
  return {m.header().sim_time_s(), Eigen::Vector3d(v.x(), v.y(), v.z())};
}

AltimeterSample from_idl(const coop::Altimeter& m) {
  return {m.header().sim_time_s(), m.height_m()};
}

VelocityCommand from_idl(const coop::UavVelocityCommand& m) {
  VelocityCommand c;
  c.stamp_s = m.header().sim_time_s();
  const auto& v = m.velocity_m_s();
  c.velocity_m_s = Eigen::Vector3d(v.x(), v.y(), v.z());
  c.yaw_rate_rad_s = m.yaw_rate_rad_s();
  c.valid_for_s = m.valid_for_s();
  return c;
}

void to_idl(const RotorSpeeds& speed_rad_s, double stamp_s, coop::RotorSpeedCommand& out) {
  out.header().sim_time_s(stamp_s);
  for (std::size_t i = 0; i < 4; ++i) {
    out.rotor_speed_rad_s()[i] = speed_rad_s[i];
  }
}

void to_idl(const Eigen::Vector3d& velocity_m_s, double yaw_rate_rad_s, double stamp_s,
            coop::UavVelocityCommand& out) {
  out.header().sim_time_s(stamp_s);
  out.velocity_m_s().x(velocity_m_s.x());
  out.velocity_m_s().y(velocity_m_s.y());
  out.velocity_m_s().z(velocity_m_s.z());
  out.yaw_rate_rad_s(yaw_rate_rad_s);
  out.valid_for_s(0.0);
}

}  // namespace coop::uav
