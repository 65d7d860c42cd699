#include "coop/sim/quadrotor.hpp"

#include <algorithm>
#include <cmath>

namespace coop::sim {
namespace {

constexpr double kMaxFailsafeTiltRad = 20.0 * 3.14159265358979323846 / 180.0;
constexpr double kFailsafeVelocityGain_1_s = 2.0;
constexpr double kFailsafeAttitudeGain_1_s2 = 40.0;
constexpr double kFailsafeRateGain_1_s = 10.0;

double yaw_of(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

double motor_time_constant_s(const QuadrotorParams& params, double from_rad_s, double to_rad_s) {
  return to_rad_s > from_rad_s ? params.motor_time_constant_up_s
                               : params.motor_time_constant_down_s;
}

}  // namespace

double hover_rotor_speed_rad_s(const QuadrotorParams& params, double gravity_m_s2) {
  return std::sqrt(params.mass_kg * gravity_m_s2 / (4.0 * params.thrust_coefficient_n_s2));
}

Eigen::Vector3d rotor_position_body_m(const QuadrotorParams& params, int rotor) {
  const double a = params.arm_length_m / std::sqrt(2.0);
  switch (rotor) {
    case 0:
      return {a, -a, 0.0};  // front-right
    case 1:
      return {-a, a, 0.0};  // rear-left
    case 2:
      return {a, a, 0.0};  // front-left
    default:
      return {-a, -a, 0.0};  // rear-right
  }
}

double rotor_spin_direction(int rotor) { return rotor < 2 ? 1.0 : -1.0; }

RotorWrench rotor_wrench(const QuadrotorParams& params, const RotorSpeeds& speed_rad_s) {
  RotorWrench wrench;
  for (int i = 0; i < 4; ++i) {
    const double w2 =
        speed_rad_s[static_cast<std::size_t>(i)] * speed_rad_s[static_cast<std::size_t>(i)];
    const double thrust_n = params.thrust_coefficient_n_s2 * w2;
    const Eigen::Vector3d r = rotor_position_body_m(params, i);
    wrench.thrust_n += thrust_n;
    wrench.torque_n_m.x() += r.y() * thrust_n;
    wrench.torque_n_m.y() -= r.x() * thrust_n;
    wrench.torque_n_m.z() -= rotor_spin_direction(i) * params.torque_coefficient_n_m_s2 * w2;
  }
  return wrench;
}

QuadrotorModel::QuadrotorModel(const QuadrotorParams& params, double gravity_m_s2)
    : params_(params),
      gravity_m_s2_(gravity_m_s2),
      hover_speed_rad_s_(hover_rotor_speed_rad_s(params, gravity_m_s2)),
      inverse_inertia_(params.inertia_kg_m2.cwiseInverse()) {
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d r = rotor_position_body_m(params, i);
    const double k_f = params.thrust_coefficient_n_s2;
    mixer_.col(i) << k_f, r.y() * k_f, -r.x() * k_f,
        -rotor_spin_direction(i) * params.torque_coefficient_n_m_s2;
  }
  inverse_mixer_ = mixer_.inverse();
}

QuadrotorModel::Vector13d QuadrotorModel::derivative(const Vector13d& x,
                                                     const RotorSpeeds& speed_rad_s,
                                                     const Eigen::Vector3d& wind_m_s) const {
  const Eigen::Vector3d v = x.segment<3>(3);
  const Eigen::Quaterniond q = Eigen::Quaterniond(x(6), x(7), x(8), x(9)).normalized();
  const Eigen::Vector3d omega = x.segment<3>(10);
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const RotorWrench wrench = rotor_wrench(params_, speed_rad_s);

  const Eigen::Vector3d air_body = R.transpose() * (v - wind_m_s);
  const Eigen::Vector3d drag_world = -(R * params_.linear_drag_n_s_m.cwiseProduct(air_body));
  const Eigen::Vector3d force_world = R.col(2) * wrench.thrust_n + drag_world;

  const Eigen::Vector3d J_omega = params_.inertia_kg_m2.cwiseProduct(omega);
  const Eigen::Vector3d torque =
      wrench.torque_n_m - params_.angular_drag_n_m_s.cwiseProduct(omega) - omega.cross(J_omega);

  Vector13d dx;
  dx.segment<3>(0) = v;
  dx.segment<3>(3) = force_world / params_.mass_kg;
  dx(5) -= gravity_m_s2_;
  const double qw = x(6), qx = x(7), qy = x(8), qz = x(9);
  dx(6) = -0.5 * (qx * omega.x() + qy * omega.y() + qz * omega.z());
  dx(7) = 0.5 * (qw * omega.x() + qy * omega.z() - qz * omega.y());
  dx(8) = 0.5 * (qw * omega.y() + qz * omega.x() - qx * omega.z());
  dx(9) = 0.5 * (qw * omega.z() + qx * omega.y() - qy * omega.x());
  dx.segment<3>(10) = inverse_inertia_.cwiseProduct(torque);
  return dx;
}

void QuadrotorModel::step(QuadrotorState& state, const RotorSpeeds& command_rad_s,
                          const Eigen::Vector3d& wind_m_s, double dt_s) const {
  // Exact first-order motor response w(t) = c + (w0 - c) exp(-t / tau) at t = 0, dt/2, dt.
  RotorSpeeds speed_mid{};
  RotorSpeeds speed_end{};
  for (std::size_t i = 0; i < 4; ++i) {
    const double target = std::clamp(command_rad_s[i], 0.0, params_.max_rotor_speed_rad_s);
    const double start = state.rotor_speed_rad_s[i];
    const double tau_s = motor_time_constant_s(params_, start, target);
    speed_mid[i] = target + (start - target) * std::exp(-0.5 * dt_s / tau_s);
    speed_end[i] = target + (start - target) * std::exp(-dt_s / tau_s);
  }

  Vector13d x;
  x.segment<3>(0) = state.position_m;
  x.segment<3>(3) = state.velocity_m_s;
  x(6) = state.attitude.w();
  x(7) = state.attitude.x();
  x(8) = state.attitude.y();
  x(9) = state.attitude.z();
  x.segment<3>(10) = state.angular_velocity_rad_s;

  const Vector13d k1 = derivative(x, state.rotor_speed_rad_s, wind_m_s);
  const Vector13d k2 = derivative(x + 0.5 * dt_s * k1, speed_mid, wind_m_s);
  const Vector13d k3 = derivative(x + 0.5 * dt_s * k2, speed_mid, wind_m_s);
  const Vector13d k4 = derivative(x + dt_s * k3, speed_end, wind_m_s);
  x += (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);

  state.position_m = x.segment<3>(0);
  state.velocity_m_s = x.segment<3>(3);
  state.attitude = Eigen::Quaterniond(x(6), x(7), x(8), x(9)).normalized();
  state.angular_velocity_rad_s = x.segment<3>(10);
  state.rotor_speed_rad_s = speed_end;

  // Flat ground, unilateral and inelastic: the landing gear stops the body and sets it level.
  if (state.position_m.z() <= 0.0 && state.velocity_m_s.z() <= 0.0) {
    const double yaw_rad = yaw_of(state.attitude);
    state.position_m.z() = 0.0;
    state.velocity_m_s.setZero();
    state.angular_velocity_rad_s.setZero();
    state.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
    state.on_ground = true;
  } else {
    state.on_ground = false;
  }
}

RotorSpeeds QuadrotorModel::mix(double thrust_n, const Eigen::Vector3d& torque_n_m) const {
  const Eigen::Vector4d wrench(thrust_n, torque_n_m.x(), torque_n_m.y(), torque_n_m.z());
  const Eigen::Vector4d w2 = inverse_mixer_ * wrench;
  const double max_w2 = params_.max_rotor_speed_rad_s * params_.max_rotor_speed_rad_s;
  RotorSpeeds speed{};
  for (int i = 0; i < 4; ++i) {
    speed[static_cast<std::size_t>(i)] = std::sqrt(std::clamp(w2(i), 0.0, max_w2));
  }
  return speed;
}

RotorSpeeds QuadrotorModel::stabilize(const QuadrotorState& state,
                                      const Eigen::Vector3d& target_velocity_m_s) const {
  Eigen::Vector3d accel = kFailsafeVelocityGain_1_s * (target_velocity_m_s - state.velocity_m_s);
  const double max_horizontal = gravity_m_s2_ * std::tan(kMaxFailsafeTiltRad);
  const double horizontal = accel.head<2>().norm();
  if (horizontal > max_horizontal) {
    accel.head<2>() *= max_horizontal / horizontal;
  }
  accel.z() = std::max(accel.z() + gravity_m_s2_, 0.2 * gravity_m_s2_);

  const Eigen::Matrix3d R = state.attitude.toRotationMatrix();
  const double thrust_n = std::max(0.0, params_.mass_kg * accel.dot(R.col(2)));
  const double yaw_rad = yaw_of(state.attitude);
  const Eigen::Vector3d z_d = accel.normalized();
  const Eigen::Vector3d x_c(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Eigen::Vector3d y_d = z_d.cross(x_c).normalized();
  Eigen::Matrix3d R_d;
  R_d.col(0) = y_d.cross(z_d);
  R_d.col(1) = y_d;
  R_d.col(2) = z_d;
  const Eigen::Matrix3d E = R_d.transpose() * R - R.transpose() * R_d;
  const Eigen::Vector3d e_R = 0.5 * Eigen::Vector3d(E(2, 1), E(0, 2), E(1, 0));
  const Eigen::Vector3d& omega = state.angular_velocity_rad_s;
  const Eigen::Vector3d J_omega = params_.inertia_kg_m2.cwiseProduct(omega);
  const Eigen::Vector3d torque_n_m =
      params_.inertia_kg_m2.cwiseProduct(-kFailsafeAttitudeGain_1_s2 * e_R -
                                         kFailsafeRateGain_1_s * omega) +
      omega.cross(J_omega);
  return mix(thrust_n, torque_n_m);
}

}  // namespace coop::sim
