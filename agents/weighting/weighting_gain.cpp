#include "weighting_gain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coop::weighting {

WeightingGainBroadcaster::WeightingGainBroadcaster(double k_oa_s_m, double stale_after_s,
                                                   std::vector<std::uint32_t> team_ids)
    : k_oa_(k_oa_s_m), stale_after_s_(stale_after_s), team_(team_ids.begin(), team_ids.end()) {
  if (!std::isfinite(k_oa_s_m) || k_oa_s_m < 0.0 || k_oa_s_m > kMaxKoaSM) {
    throw std::invalid_argument("k_oa_s_m must be in [0, 1e4]");
  }
  if (!std::isfinite(stale_after_s) || stale_after_s <= 0.0) {
    throw std::invalid_argument("stale_after_s must be > 0");
  }
  if (team_.size() != team_ids.size()) {
    throw std::invalid_argument("team_ids contains a duplicate id");
  }
}

bool WeightingGainBroadcaster::on_oa(std::uint32_t id, double sim_time_s,
                                     const Eigen::Vector2d& v_oa_m_s) {
  if (!team_.empty() && team_.count(id) == 0) {
    if (unknown_ids_.size() < 64) {
      unknown_ids_.insert(id);
    }
    ++rejected_;
    return false;
  }
  if (!std::isfinite(sim_time_s) || !v_oa_m_s.allFinite() || v_oa_m_s.norm() > 10.0 ||
      (has_now_ && sim_time_s > now_s_ + kMaxLeadS)) {
    ++rejected_;
    return false;
  }
  const Term term{sim_time_s, v_oa_m_s.norm()};
  const auto it = terms_.find(id);
  if (it == terms_.end()) {
    terms_.emplace(id, Terms{term, std::nullopt});
  } else if (sim_time_s > it->second.latest.sim_time_s) {
    it->second.before = it->second.latest;
    it->second.latest = term;
  } else if (sim_time_s == it->second.latest.sim_time_s) {
    it->second.latest = term;  // a second sample for the same time replaces the first
  }                            // an older one (received late) changes nothing
  return true;
}

bool WeightingGainBroadcaster::set_k_oa(double k_oa_s_m) {
  if (!std::isfinite(k_oa_s_m) || k_oa_s_m < 0.0 || k_oa_s_m > kMaxKoaSM) {
    ++rejected_;
    return false;
  }
  k_oa_ = k_oa_s_m;
  return true;
}

GainResult WeightingGainBroadcaster::gain(double now_s) {
  has_now_ = true;
  now_s_ = now_s;
  GainResult r;
  for (const auto& [id, terms] : terms_) {
    const Term* use = &terms.latest;
    if (only_earlier_ && !(use->sim_time_s < now_s - kSameTickS)) {
      use = terms.before ? &*terms.before : nullptr;
    }
    if (use == nullptr) continue;
    const Term& t = *use;
    if (now_s - t.sim_time_s <= stale_after_s_) {
      ++r.contributors;
      r.max_v_oa_m_s = std::max(r.max_v_oa_m_s, t.norm_m_s);
    }
  }
  r.w_g = 1.0 + k_oa_ * r.max_v_oa_m_s;
  return r;
}

}  // namespace coop::weighting
