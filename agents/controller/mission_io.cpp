#include "mission_io.hpp"

namespace coop::controller {
namespace {

control::Scheme scheme_from_scenario(scenario::Scheme s) {
  switch (s) {
    case scenario::SCHEME_1:
      return control::Scheme::kScheme1;
    case scenario::SCHEME_2_ADAPTIVE:
      return control::Scheme::kScheme2Adaptive;
    default:
      return control::Scheme::kScheme2;
  }
}

}  // namespace

std::optional<control::Scheme> parse_scheme(const std::string& text) {
  if (text == "1") return control::Scheme::kScheme1;
  if (text == "2") return control::Scheme::kScheme2;
  if (text == "2a") return control::Scheme::kScheme2Adaptive;
  return std::nullopt;
}

const char* scheme_name(control::Scheme scheme) {
  switch (scheme) {
    case control::Scheme::kScheme1:
      return "scheme 1";
    case control::Scheme::kScheme2:
      return "scheme 2";
    case control::Scheme::kScheme2Adaptive:
      return "scheme 2 adaptive";
  }
  return "?";
}

control::Mission mission_from_scenario(const scenario::Mission& m) {
  control::Mission c;
  c.sigma_star = {m.sigma_star().x(), m.sigma_star().y()};
  c.gamma_star = m.gamma_star();
  c.formation_enabled = m.formation_enabled();
  c.formation_radius_m = m.formation_radius_m();
  c.v_nav_m_s = {m.nav_velocity_m_s().x(), m.nav_velocity_m_s().y()};
  c.k_p_1_s = {m.k_p().x(), m.k_p().y(), m.k_p().z()};
  c.k_s_1_s = m.k_s();
  c.scheme = scheme_from_scenario(m.scheme());
  c.w_A = Eigen::Vector3d::Constant(m.w_a() > 0.0 ? m.w_a() : 1.0);
  c.w_G = m.w_g() > 0.0 ? m.w_g() : 1.0;
  c.k_oa_s_m = m.k_oa_s_m();
  return c;
}

control::Mission mission_from_idl(const coop::MissionSettings& m) {
  control::Mission c;
  c.sigma_star = {m.sigma_star().x(), m.sigma_star().y()};
  c.gamma_star = m.gamma_star();
  c.formation_enabled = m.formation_enabled();
  c.formation_radius_m = m.formation_radius_m();
  c.v_nav_m_s = {m.nav_velocity_m_s().x(), m.nav_velocity_m_s().y()};
  c.k_p_1_s = {m.k_p().x(), m.k_p().y(), m.k_p().z()};
  c.k_s_1_s = m.k_s();
  switch (m.scheme()) {
    case coop::SCHEME_1:
      c.scheme = control::Scheme::kScheme1;
      break;
    case coop::SCHEME_2:
      c.scheme = control::Scheme::kScheme2;
      break;
    case coop::SCHEME_2_ADAPTIVE:
      c.scheme = control::Scheme::kScheme2Adaptive;
      break;
    default:
      // Not a scheme (a corrupted or foreign sample): kept as such, so that check_mission
      // refuses the mission instead of it silently becoming one of the schemes.
      c.scheme = static_cast<control::Scheme>(static_cast<std::uint8_t>(m.scheme()));
      break;
  }
  c.w_A = {m.w_a().x(), m.w_a().y(), m.w_a().z()};
  c.w_G = m.w_g();
  c.k_oa_s_m = m.k_oa_s_m();
  return c;
}

void mission_to_idl(const control::Mission& c, coop::MissionSettings& m) {
  m.sigma_star().x(c.sigma_star.x());
  m.sigma_star().y(c.sigma_star.y());
  m.gamma_star(c.gamma_star);
  m.formation_enabled(c.formation_enabled);
  m.formation_radius_m(c.formation_radius_m);
  m.nav_velocity_m_s().x(c.v_nav_m_s.x());
  m.nav_velocity_m_s().y(c.v_nav_m_s.y());
  m.k_p().x(c.k_p_1_s.x());
  m.k_p().y(c.k_p_1_s.y());
  m.k_p().z(c.k_p_1_s.z());
  m.k_s(c.k_s_1_s);
  m.scheme(c.scheme == control::Scheme::kScheme1   ? coop::SCHEME_1
           : c.scheme == control::Scheme::kScheme2 ? coop::SCHEME_2
                                                   : coop::SCHEME_2_ADAPTIVE);
  m.w_a().x(c.w_A.x());
  m.w_a().y(c.w_A.y());
  m.w_a().z(c.w_A.z());
  m.w_g(c.w_G);
  m.k_oa_s_m(c.k_oa_s_m);
}

}  // namespace coop::controller
