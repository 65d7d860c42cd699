/// @file
/// WeightingGainBroadcaster: w_G = 1 + k_oa * max_i ||v_oa,i|| over the UGVs whose v_oa,i is
/// fresh (paper section 5, control.md 6.3). No DDS.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <Eigen/Core>

namespace coop::weighting {

struct GainResult {
  double w_g = 1.0;
  double max_v_oa_m_s = 0.0;
  std::uint32_t contributors = 0;  ///< UGVs with a fresh v_oa
};

class WeightingGainBroadcaster {
 public:
  /// Largest slope accepted (s/m): with |v_oa| <= 10 m/s, w_G stays below 1e5.
  static constexpr double kMaxKoaSM = 1e4;
  /// A v_oa stamped more than this past the latest gain() time is refused (it would count as
  /// fresh that long).
  static constexpr double kMaxLeadS = 1.0;
  /// Stamps closer than this are the same tick (sim times are sums of tick periods).
  static constexpr double kSameTickS = 1e-9;

  /// @param k_oa_s_m slope, in [0, kMaxKoaSM]; @param stale_after_s a v_oa older than this is
  /// left out (> 0); @param team_ids the team's robot ids (empty: any id is taken).
  WeightingGainBroadcaster(double k_oa_s_m, double stale_after_s,
                           std::vector<std::uint32_t> team_ids = {});

  /// Returns false (and counts) for a non-finite, absurd (> 10 m/s) or future-stamped term, and
  /// for a robot outside the team (remembered in unknown_ids(), the first 64).
  bool on_oa(std::uint32_t id, double sim_time_s, const Eigen::Vector2d& v_oa_m_s);
  /// Returns false for an invalid slope (keeps the current one).
  bool set_k_oa(double k_oa_s_m);
  /// The gain at `now_s` (also the reference time of the future-stamp check).
  GainResult gain(double now_s);
  /// Lockstep: gain(now) uses, per robot, the newest term stamped strictly before `now`. The
  /// UGVs publish v_oa of the current tick while this agent may already be computing it, so
  /// whether that term arrived in time is a race; the previous tick's term is always there.
  void set_only_earlier_terms(bool on) { only_earlier_ = on; }
  double k_oa_s_m() const { return k_oa_; }
  std::uint64_t rejected() const { return rejected_; }
  const std::set<std::uint32_t>& unknown_ids() const { return unknown_ids_; }

 private:
  struct Term {
    double sim_time_s;
    double norm_m_s;
  };
  double k_oa_;
  double stale_after_s_;
  std::set<std::uint32_t> team_;
  struct Terms {
    Term latest;
    std::optional<Term> before;  ///< the one `latest` replaced
  };
  std::map<std::uint32_t, Terms> terms_;
  bool only_earlier_ = false;
  std::set<std::uint32_t> unknown_ids_;
  std::uint64_t rejected_ = 0;
  bool has_now_ = false;
  double now_s_ = 0.0;
};

}  // namespace coop::weighting
