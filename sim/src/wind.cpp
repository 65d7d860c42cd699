#include "coop/sim/wind.hpp"

#include <cmath>

namespace coop::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

WindModel::WindModel(const WindConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed), velocity_m_s_(config.mean_m_s) {
  if (config_.turbulence_sigma_m_s > 0.0) {
    for (int i = 0; i < 3; ++i) {
      turbulence_m_s_(i) = config_.turbulence_sigma_m_s * rng_.normal();
    }
  }
  velocity_m_s_ = config_.mean_m_s + turbulence_m_s_;
}

const Eigen::Vector3d& WindModel::advance(double dt_s) {
  if (config_.turbulence_sigma_m_s > 0.0) {
    const double decay = std::exp(-dt_s / config_.turbulence_time_constant_s);
    const double drive = config_.turbulence_sigma_m_s * std::sqrt(1.0 - decay * decay);
    for (int i = 0; i < 3; ++i) {
      turbulence_m_s_(i) = decay * turbulence_m_s_(i) + drive * rng_.normal();
    }
  }

  double gust_m_s = 0.0;
  if (config_.gust_rate_hz > 0.0 && config_.gust_peak_m_s > 0.0) {
    if (gust_active_) {
      gust_elapsed_s_ += dt_s;
      if (gust_elapsed_s_ >= config_.gust_duration_s) {
        gust_active_ = false;
      }
    } else if (rng_.bernoulli(config_.gust_rate_hz * dt_s)) {
      const double heading = kTwoPi * rng_.uniform();
      gust_direction_ = Eigen::Vector3d(std::cos(heading), std::sin(heading), 0.0);
      gust_peak_m_s_ = config_.gust_peak_m_s * (0.5 + 0.5 * rng_.uniform());
      gust_elapsed_s_ = 0.0;
      gust_active_ = true;
    }
    if (gust_active_) {
      gust_m_s = 0.5 * gust_peak_m_s_ *
                 (1.0 - std::cos(kTwoPi * gust_elapsed_s_ / config_.gust_duration_s));
    }
  }

  velocity_m_s_ = config_.mean_m_s + turbulence_m_s_ + gust_m_s * gust_direction_;
  return velocity_m_s_;
}

}  // namespace coop::sim
