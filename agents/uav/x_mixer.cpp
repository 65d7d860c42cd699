#include "x_mixer.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace coop::uav {
namespace {

Eigen::Vector2d rotor_position_m(double arm_length_m, int rotor) {
  const double a = arm_length_m / std::sqrt(2.0);
  switch (rotor) {
    case 0:
      return {a, -a};  // front-right
    case 1:
      return {-a, a};  // rear-left
    case 2:
      return {a, a};  // front-left
    default:
      return {-a, -a};  // rear-right
  }
}

/// +1 counter-clockwise (FR, RL), -1 clockwise (FL, RR).
double spin(int rotor) { return rotor < 2 ? 1.0 : -1.0; }

}  // namespace

XMixer::XMixer(const AirframeParams& params) : params_(params) {
  const double k_f = params.thrust_coefficient_n_s2;
  const double k_m = params.torque_coefficient_n_m_s2;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d r = rotor_position_m(params.arm_length_m, i);
    mixer_.col(i) << k_f, r.y() * k_f, -r.x() * k_f, -spin(i) * k_m;
  }
  inverse_mixer_ = mixer_.inverse();
}

double XMixer::max_total_thrust_n() const {
  return 4.0 * params_.thrust_coefficient_n_s2 * params_.max_rotor_speed_rad_s *
         params_.max_rotor_speed_rad_s;
}

double XMixer::hover_speed_rad_s() const {
  return std::sqrt(params_.mass_kg * params_.gravity_m_s2 /
                   (4.0 * params_.thrust_coefficient_n_s2));
}

void XMixer::wrench(const RotorSpeeds& speed_rad_s, double* thrust_n,
                    Eigen::Vector3d* torque_n_m) const {
  Eigen::Vector4d w2;
  for (std::size_t i = 0; i < 4; ++i) {
    w2(static_cast<Eigen::Index>(i)) = speed_rad_s[i] * speed_rad_s[i];
  }
  const Eigen::Vector4d u = mixer_ * w2;
  *thrust_n = u(0);
  *torque_n_m = u.tail<3>();
}

RotorSpeeds XMixer::mix(double thrust_n, const Eigen::Vector3d& torque_n_m,
                        MixerResult* result) const {
  MixerResult r;
  const double lo = params_.min_rotor_speed_rad_s * params_.min_rotor_speed_rad_s;
  const double hi = params_.max_rotor_speed_rad_s * params_.max_rotor_speed_rad_s;
  // In the X layout the thrust column of the inverse mixer is uniform: every rotor's w^2 moves by
  // T / (4 k_f).
  const double per_newton = inverse_mixer_(0, 0);
  const double wanted_base = thrust_n * per_newton;
  double base = std::clamp(wanted_base, lo, hi);

  Eigen::Vector4d roll_pitch =
      inverse_mixer_.col(1) * torque_n_m.x() + inverse_mixer_.col(2) * torque_n_m.y();
  const Eigen::Vector4d yaw = inverse_mixer_.col(3) * torque_n_m.z();

  double low = roll_pitch.minCoeff();
  double high = roll_pitch.maxCoeff();
  if (high - low > hi - lo) {
    r.roll_pitch_scale = (hi - lo) / (high - low);
    roll_pitch *= r.roll_pitch_scale;
    low *= r.roll_pitch_scale;
    high *= r.roll_pitch_scale;
  }
  base = std::clamp(base, lo - low, hi - high);
  r.thrust_shift_n = (base - wanted_base) / per_newton;

  const Eigen::Vector4d w2 = Eigen::Vector4d::Constant(base) + roll_pitch;
  double yaw_scale = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (yaw(i) > 0.0) {
      yaw_scale = std::min(yaw_scale, (hi - w2(i)) / yaw(i));
    } else if (yaw(i) < 0.0) {
      yaw_scale = std::min(yaw_scale, (lo - w2(i)) / yaw(i));
    }
  }
  r.yaw_scale = std::max(0.0, yaw_scale);
  const Eigen::Vector4d total = w2 + r.yaw_scale * yaw;

  RotorSpeeds speed{};
  for (int i = 0; i < 4; ++i) {
    speed[static_cast<std::size_t>(i)] = std::sqrt(std::clamp(total(i), lo, hi));
  }
  r.saturated = r.roll_pitch_scale < 1.0 || r.yaw_scale < 1.0 || std::abs(r.thrust_shift_n) > 1e-9;
  if (result != nullptr) {
    *result = r;
  }
  return speed;
}

}  // namespace coop::uav
