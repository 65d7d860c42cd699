/// @file
/// Wind: a mean velocity, plus per-axis Ornstein-Uhlenbeck turbulence (a first-order
/// Gauss-Markov process, discretized exactly), plus discrete horizontal "1 - cosine" gusts that
/// start at Poisson-distributed times, each with a random direction and peak. All random draws
/// come from one seeded stream, one draw sequence per physics step, so the wind is reproducible.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "coop/sim/random.hpp"

namespace coop::sim {

/// Wind parameters. Default: no wind. A breezy, Gazebo-like setting is mean (1, 0, 0) m/s,
/// turbulence 0.3 m/s over 2 s, gusts at 0.1 Hz peaking at 2 m/s over 2 s.
struct WindConfig {
  Eigen::Vector3d mean_m_s = Eigen::Vector3d::Zero();  ///< W
  double turbulence_sigma_m_s = 0.0;                   ///< stationary std of each axis, >= 0
  double turbulence_time_constant_s = 2.0;             ///< correlation time, > 0
  double gust_rate_hz = 0.0;                           ///< mean gust starts per second, >= 0
  double gust_peak_m_s = 0.0;    ///< largest gust peak; each draws [0.5, 1] of it
  double gust_duration_s = 2.0;  ///< length of one gust, > 0
};

/// Wind state, advanced once per physics step.
class WindModel {
 public:
  WindModel(const WindConfig& config, std::uint64_t seed);

  /// Advances by dt_s and returns the wind velocity (W, m/s) to hold over the next step.
  const Eigen::Vector3d& advance(double dt_s);
  /// The current wind velocity, W, m/s.
  const Eigen::Vector3d& velocity_m_s() const { return velocity_m_s_; }

 private:
  WindConfig config_;
  RandomStream rng_;
  Eigen::Vector3d turbulence_m_s_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gust_direction_ = Eigen::Vector3d::Zero();
  double gust_peak_m_s_ = 0.0;
  double gust_elapsed_s_ = 0.0;
  bool gust_active_ = false;
  Eigen::Vector3d velocity_m_s_ = Eigen::Vector3d::Zero();
};

}  // namespace coop::sim
