/// @file
/// The mission message tests publish: paper_sim1's gains, formation on, a chosen scheme.
#pragma once

#include <cstdint>

#include "task.h"

namespace coop::testing {

/// A valid coop::MissionSettings (gamma* 0.0625, radius 0.5 m, K_p = 1, k_s = 1, W = 1,
/// k_oa = 200 s/m) with `revision` and `scheme`.
inline coop::MissionSettings valid_mission(std::uint32_t revision,
                                           coop::Scheme scheme = coop::SCHEME_2_ADAPTIVE) {
  coop::MissionSettings m;
  m.revision(revision);
  m.gamma_star(0.0625);
  m.formation_radius_m(0.5);
  m.formation_enabled(true);
  m.k_p().x(1);
  m.k_p().y(1);
  m.k_p().z(1);
  m.k_s(1);
  m.scheme(scheme);
  m.w_a().x(1);
  m.w_a().y(1);
  m.w_a().z(1);
  m.w_g(1);
  m.k_oa_s_m(200);
  return m;
}

}  // namespace coop::testing
