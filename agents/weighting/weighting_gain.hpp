/// @file
/// WeightingGainBroadcaster: w_G = 1 + k_oa * max_i ||v_oa,i|| over the UGVs whose v_oa,i is
/// fresh (paper section 5, control.md 6.3). No DDS.
#pragma once

#include <cstdint>
#include <map>

#include <Eigen/Core>

namespace coop::weighting {

struct GainResult {
  double w_g = 1.0;
  double max_v_oa_m_s = 0.0;
  std::uint32_t contributors = 0;  ///< UGVs with a fresh v_oa
};

class WeightingGainBroadcaster {
 public:
  /// @param k_oa_s_m slope, >= 0; @param stale_after_s a v_oa older than this is left out (> 0).
  WeightingGainBroadcaster(double k_oa_s_m, double stale_after_s);

  /// Returns false (and counts) for a non-finite or absurd (> 10 m/s) term.
  bool on_oa(std::uint32_t id, double sim_time_s, const Eigen::Vector2d& v_oa_m_s);
  /// Returns false for an invalid slope (keeps the current one).
  bool set_k_oa(double k_oa_s_m);
  GainResult gain(double now_s) const;
  double k_oa_s_m() const { return k_oa_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  struct Term {
    double sim_time_s;
    double norm_m_s;
  };
  double k_oa_;
  double stale_after_s_;
  std::map<std::uint32_t, Term> terms_;
  std::uint64_t rejected_ = 0;
};

}  // namespace coop::weighting
