#include "scenario_world.hpp"

namespace coop::sim {

WorldConfig world_config_from(const scenario::Scenario& s) {
  WorldConfig c;
  c.seed = s.seed() != 0 ? s.seed() : 1;
  c.ideal_kinematics = s.ideal_kinematics();
  if (s.has_command_timeout_s()) {
    c.command_timeout_s = s.command_timeout_s();
  }
  c.uav.position_m = {s.uav().position_m().x(), s.uav().position_m().y(), s.uav().position_m().z()};
  c.uav.yaw_rad = s.uav().yaw_rad();
  for (const auto& u : s.ugvs()) {
    UgvConfig ugv;
    ugv.id = u.id();
    ugv.position_m = {u.position_m().x(), u.position_m().y()};
    ugv.heading_rad = u.heading_rad();
    c.ugvs.push_back(ugv);
  }
  for (const auto& o : s.obstacles()) {
    Circle circle;
    circle.center_m = {o.center_m().x(), o.center_m().y()};
    circle.radius_m = o.radius_m();
    c.obstacles.push_back(circle);
  }
  const auto& w = s.wind();
  c.wind.mean_m_s = {w.mean_m_s().x(), w.mean_m_s().y(), w.mean_m_s().z()};
  c.wind.turbulence_sigma_m_s = w.turbulence_sigma_m_s();
  if (w.turbulence_time_constant_s() > 0.0) {
    c.wind.turbulence_time_constant_s = w.turbulence_time_constant_s();
  }
  c.wind.gust_rate_hz = w.gust_rate_hz();
  c.wind.gust_peak_m_s = w.gust_peak_m_s();
  if (w.gust_duration_s() > 0.0) {
    c.wind.gust_duration_s = w.gust_duration_s();
  }

  const auto& r = s.rates();
  if (r.has_physics_hz()) c.physics_hz = r.physics_hz();
  if (r.has_camera_hz()) c.sensors.camera.rate_hz = r.camera_hz();
  if (r.has_imu_hz()) c.sensors.imu.rate_hz = r.imu_hz();
  if (r.has_altimeter_hz()) c.sensors.altimeter.rate_hz = r.altimeter_hz();
  if (r.has_velocity_hz()) c.sensors.velocity.rate_hz = r.velocity_hz();
  if (r.has_encoder_hz()) c.sensors.encoders.rate_hz = r.encoder_hz();
  if (r.has_laser_hz()) c.sensors.laser.rate_hz = r.laser_hz();
  if (r.has_ground_truth_hz()) c.sensors.ground_truth.rate_hz = r.ground_truth_hz();
  const auto& ph = s.sensor_phases();
  c.sensors.imu.phase_s = ph.imu_s();
  c.sensors.altimeter.phase_s = ph.altimeter_s();
  c.sensors.velocity.phase_s = ph.velocity_s();
  c.sensors.camera.phase_s = ph.camera_s();
  c.sensors.encoders.phase_s = ph.encoder_s();
  c.sensors.laser.phase_s = ph.laser_s();
  c.sensors.ground_truth.phase_s = ph.ground_truth_s();

  if (s.ideal_sensors()) {
    c.sensors = c.sensors.without_noise();
  }
  const auto& n = s.noise();
  if (n.has_camera_pixel_sigma()) c.sensors.camera.pixel_sigma_px = n.camera_pixel_sigma();
  if (n.has_camera_miss_probability()) {
    c.sensors.camera.miss_probability = n.camera_miss_probability();
  }
  if (n.has_camera_false_positive_rate()) {
    c.sensors.camera.false_positives_per_frame = n.camera_false_positive_rate();
  }
  if (n.has_imu_gyro_sigma_rad_s()) {
    c.sensors.imu.gyro_noise_density_rad_s_sqrt_hz = n.imu_gyro_sigma_rad_s();
  }
  if (n.has_imu_accel_sigma_m_s2()) {
    c.sensors.imu.accel_noise_density_m_s2_sqrt_hz = n.imu_accel_sigma_m_s2();
  }
  if (n.has_imu_attitude_sigma_rad()) c.sensors.imu.attitude_sigma_rad = n.imu_attitude_sigma_rad();
  if (n.has_altimeter_sigma_m()) c.sensors.altimeter.sigma_m = n.altimeter_sigma_m();
  if (n.has_velocity_sigma_m_s()) c.sensors.velocity.sigma_m_s = n.velocity_sigma_m_s();
  if (n.has_encoder_sigma_rad()) c.sensors.encoders.angle_sigma_rad = n.encoder_sigma_rad();
  if (n.has_laser_sigma_m()) c.sensors.laser.sigma_m = n.laser_sigma_m();
  return c;
}

double tick_rate_hz(const scenario::Scenario& s) {
  return s.rates().has_tick_hz() ? s.rates().tick_hz() : 100.0;
}

}  // namespace coop::sim
