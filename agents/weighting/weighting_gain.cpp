#include "weighting_gain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coop::weighting {

WeightingGainBroadcaster::WeightingGainBroadcaster(double k_oa_s_m, double stale_after_s)
    : k_oa_(k_oa_s_m), stale_after_s_(stale_after_s) {
  if (!std::isfinite(k_oa_s_m) || k_oa_s_m < 0.0) {
    throw std::invalid_argument("k_oa_s_m must be >= 0");
  }
  if (!std::isfinite(stale_after_s) || stale_after_s <= 0.0) {
    throw std::invalid_argument("stale_after_s must be > 0");
  }
}

bool WeightingGainBroadcaster::on_oa(std::uint32_t id, double sim_time_s,
                                     const Eigen::Vector2d& v_oa_m_s) {
  if (!std::isfinite(sim_time_s) || !v_oa_m_s.allFinite() || v_oa_m_s.norm() > 10.0) {
    ++rejected_;
    return false;
  }
  terms_[id] = {sim_time_s, v_oa_m_s.norm()};
  return true;
}

bool WeightingGainBroadcaster::set_k_oa(double k_oa_s_m) {
  if (!std::isfinite(k_oa_s_m) || k_oa_s_m < 0.0) {
    ++rejected_;
    return false;
  }
  k_oa_ = k_oa_s_m;
  return true;
}

GainResult WeightingGainBroadcaster::gain(double now_s) const {
  GainResult r;
  for (const auto& [id, t] : terms_) {
    if (now_s - t.sim_time_s <= stale_after_s_) {
      ++r.contributors;
      r.max_v_oa_m_s = std::max(r.max_v_oa_m_s, t.norm_m_s);
    }
  }
  r.w_g = 1.0 + k_oa_ * r.max_v_oa_m_s;
  return r;
}

}  // namespace coop::weighting
