#include "controller_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "coop/runtime/qos_match.hpp"

namespace coop::controller {
namespace {

bool finite(const Eigen::MatrixBase<Eigen::Vector3d>& v) { return v.allFinite(); }

std::string ids_text(const std::vector<std::uint32_t>& ids) {
  std::string s = "{";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    s += (i == 0 ? "" : ",") + std::to_string(ids[i]);
  }
  return s + "}";
}

std::string lease_text(double lease_s) {
  return lease_s > 0.0 ? " (lease " + runtime::period_text(lease_s) + ")" : std::string();
}

template <class Vector>
void scale_to(Vector& v, double max_norm, bool& saturated) {
  const double n = v.norm();
  if (n > max_norm) {
    v *= max_norm / n;
    saturated = true;
  }
}

}  // namespace

std::optional<std::string> check_mission_plausible(const control::Mission& m,
                                                   const MissionBounds& b) {
  if (const auto err = control::check_mission(m)) {
    return std::string(err->parameter) + " " + err->requirement;
  }
  const auto too_big = [](const char* name, double v, double max) -> std::optional<std::string> {
    if (std::abs(v) <= max) return std::nullopt;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s must be at most %g (got %g)", name, max, v);
    return std::string(buf);
  };
  std::optional<std::string> e;
  if ((e = too_big("mission.k_p_1_s", m.k_p_1_s.cwiseAbs().maxCoeff(), b.max_gain_1_s)) ||
      (e = too_big("mission.k_s_1_s", m.k_s_1_s, b.max_gain_1_s)) ||
      (e = too_big("mission.sigma_star", m.sigma_star.norm(), b.max_sigma_star)) ||
      (e = too_big("mission.gamma_star", m.gamma_star, b.max_gamma_star)) ||
      (e = too_big("mission.formation_radius_m", m.formation_radius_m, b.max_formation_radius_m)) ||
      (e = too_big("mission.v_nav_m_s", m.v_nav_m_s.norm(), b.max_nav_speed_m_s)) ||
      (e = too_big("mission.w_A", m.w_A.cwiseAbs().maxCoeff(), b.max_weight)) ||
      (e = too_big("mission.w_G", m.w_G, b.max_weight)) ||
      (e = too_big("mission.k_oa_s_m", m.k_oa_s_m, b.max_k_oa_s_m))) {
    return e;
  }
  return std::nullopt;
}

ControllerCore::ControllerCore(ControllerCoreConfig config,
                               std::unique_ptr<TaskController> controller,
                               const control::Mission& mission)
    : config_(std::move(config)), controller_(std::move(controller)), mission_(mission) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(config_.estimate_timeout_s)) {
    throw std::invalid_argument("estimate_timeout_s must be > 0");
  }
  if (!positive(config_.gain_timeout_s)) throw std::invalid_argument("gain_timeout_s must be > 0");
  if (!positive(config_.alive_timeout_s))
    throw std::invalid_argument("alive_timeout_s must be > 0");
  if (!std::isfinite(config_.liveliness_lease_s) || config_.liveliness_lease_s < 0.0) {
    throw std::invalid_argument("liveliness_lease_s must be >= 0");
  }
  if (!positive(config_.command_valid_for_s)) {
    throw std::invalid_argument("command_valid_for_s must be > 0");
  }
  if (!positive(config_.max_uav_speed_m_s))
    throw std::invalid_argument("max_uav_speed_m_s must be > 0");
  if (!positive(config_.max_ugv_speed_m_s))
    throw std::invalid_argument("max_ugv_speed_m_s must be > 0");
  if (config_.team_ids.empty()) {
    throw std::invalid_argument("team_ids must name at least one UGV");
  }
  team_.insert(config_.team_ids.begin(), config_.team_ids.end());
  if (team_.size() != config_.team_ids.size()) {
    throw std::invalid_argument("team_ids contains a duplicate id");
  }
  if (const auto err = control::check_mission(mission_)) {
    throw std::invalid_argument(std::string("mission.") + err->parameter + " " + err->requirement);
  }
  input_.reserve(config_.team_ids.size());
  result_.ugv_commands.reserve(config_.team_ids.size());
}

bool ControllerCore::known(std::uint32_t id) {
  if (team_.count(id) != 0) {
    return true;
  }
  if (unknown_ids_.size() < 64) {
    unknown_ids_.insert(id);
  }
  return false;
}

bool ControllerCore::on_estimate(const EstimateInput& e) {
  const double qn = e.attitude.coeffs().norm();
  if (!std::isfinite(e.sim_time_s) || !e.attitude.coeffs().allFinite() ||
      std::abs(qn - 1.0) > 1e-3 || !finite(e.omega_body_rad_s) ||
      e.omega_body_rad_s.cwiseAbs().maxCoeff() > 50.0 || from_future(e.sim_time_s)) {
    ++rejected_;
    return false;
  }
  // A corrupted entry makes the whole sample suspect: refused (the previous estimate stays
  // fresh for estimate_timeout_s, and the next one is a camera frame away).
  for (const auto& u : e.ugvs) {
    if (!u.position_c_m.allFinite() || u.position_c_m.norm() > 1e3) {
      ++rejected_;
      return false;
    }
  }
  EstimateInput clean = e;
  clean.ugvs.clear();
  bool all_ok = true;
  for (const auto& u : e.ugvs) {
    if (!known(u.id)) {
      all_ok = false;
      continue;
    }
    clean.ugvs.push_back(u);
  }
  if (!e.ugvs.empty() && clean.ugvs.empty()) {
    return false;  // none of the team: not an estimate of this team (ids in unknown_ids())
  }
  estimate_ = std::move(clean);
  ++estimates_stored_;
  estimate_fresh_ = true;
  return all_ok;
}

bool ControllerCore::on_oa(const OaInput& oa) {
  if (!known(oa.id)) {
    return false;
  }
  if (!std::isfinite(oa.sim_time_s) || !oa.v_oa_m_s.allFinite() || oa.v_oa_m_s.norm() > 10.0 ||
      from_future(oa.sim_time_s)) {
    ++rejected_;
    return false;
  }
  oa_[oa.id] = oa;
  liveliness_lost_.erase(oa.id);  // a new sample: its writer is alive again
  return true;
}

bool ControllerCore::on_ugv_liveliness(std::uint32_t id, bool alive) {
  if (!known(id)) {
    return false;
  }
  if (alive) {
    liveliness_lost_.erase(id);
  } else {
    liveliness_lost_.insert(id);
  }
  return true;
}

bool ControllerCore::on_gain(const GainInput& g) {
  if (!std::isfinite(g.sim_time_s) || !std::isfinite(g.w_g) || g.w_g < 1.0 ||
      g.w_g > MissionBounds{}.max_weight || from_future(g.sim_time_s)) {
    ++rejected_;
    return false;
  }
  if (gain_ && g.sim_time_s < gain_->sim_time_s) {
    return true;  // received late: the newer one stays
  }
  if (gain_ && g.sim_time_s > gain_->sim_time_s) {
    gain_before_ = gain_;
  }
  gain_ = g;
  return true;
}

bool ControllerCore::set_mission(const control::Mission& mission, std::string* why) {
  if (auto err = check_mission_plausible(mission)) {
    ++rejected_;
    if (why != nullptr) {
      *why = std::move(*err);
    }
    return false;
  }
  mission_ = mission;
  return true;
}

void ControllerCore::safe(CycleResult& r, std::uint32_t flags) {
  r.v_A_m_s.setZero();
  for (auto& [id, v] : r.ugv_commands) {
    v.setZero();
  }
  r.flags |= flags | kFlagSafeCommand;
}

const CycleResult* ControllerCore::cycle(double now_s) {
  has_now_ = true;
  now_s_ = now_s;
  if (!estimate_) {
    return nullptr;
  }
  const bool stale = now_s - estimate_->sim_time_s > config_.estimate_timeout_s;
  if (!estimate_fresh_ && !(stale && !stale_reported_)) {
    return nullptr;
  }
  const auto t0 = std::chrono::steady_clock::now();
  CycleResult& r = result_;
  r.events.clear();
  r.flags = 0;
  r.sim_time_s = stale ? now_s : estimate_->sim_time_s;
  r.attitude = estimate_->attitude;
  r.omega_body_rad_s = estimate_->omega_body_rad_s;
  r.ugv_commands.clear();
  for (std::uint32_t id : config_.team_ids) {
    r.ugv_commands.emplace_back(id, Eigen::Vector2d::Zero());
  }
  estimate_fresh_ = false;
  if (stale) {
    stale_reported_ = true;
    r.events.push_back("estimate stale (" + std::to_string(now_s - estimate_->sim_time_s) +
                       " s old): every robot commanded to a safe hold");
    r.active.clear();
    r.output = nullptr;
    safe(r, kFlagStaleEstimate);
    return &r;
  }
  if (stale_reported_) {
    r.events.push_back("estimates are back: resuming the task");
    stale_reported_ = false;
  }

  // Active set: localized in this estimate and alive (its v_oa keeps arriving).
  const Eigen::Matrix3d R_A = estimate_->attitude.normalized().toRotationMatrix();
  const Eigen::Matrix3d R_WC = R_A * config_.control.camera.R_BC;
  input_.ugv_ids.clear();
  input_.r_world_m.clear();
  input_.v_oa_m_s.clear();
  r.v_oa_wall_ns.clear();
  for (const auto& u : estimate_->ugvs) {
    if (!u.localized) {
      continue;
    }
    const auto oa = oa_.find(u.id);
    const bool alive = oa != oa_.end() &&
                       now_s - oa->second.sim_time_s <= config_.alive_timeout_s &&
                       liveliness_lost_.count(u.id) == 0;
    if (!alive) {
      continue;
    }
    input_.ugv_ids.push_back(u.id);
    input_.r_world_m.push_back(R_WC * u.position_c_m);
    input_.v_oa_m_s.push_back(oa->second.v_oa_m_s);
    r.v_oa_wall_ns.push_back(oa->second.wall_time_ns);
  }
  if (input_.ugv_ids != last_active_) {
    std::string event = "active set " + ids_text(last_active_) + " -> " + ids_text(input_.ugv_ids) +
                        " (N = " + std::to_string(input_.ugv_ids.size()) + ")";
    // Why each UGV left (the earliest detector first).
    for (std::uint32_t id : last_active_) {
      if (std::find(input_.ugv_ids.begin(), input_.ugv_ids.end(), id) != input_.ugv_ids.end()) {
        continue;
      }
      const auto oa = oa_.find(id);
      const auto seen =
          std::find_if(estimate_->ugvs.begin(), estimate_->ugvs.end(),
                       [id](const EstimateInput::Ugv& u) { return u.id == id && u.localized; });
      std::string why;
      if (liveliness_lost_.count(id) != 0) {
        why = "liveliness lost" + lease_text(config_.liveliness_lease_s);
      } else if (oa == oa_.end()) {
        why = "no v_oa";
      } else if (now_s - oa->second.sim_time_s > config_.alive_timeout_s) {
        char age[48];
        std::snprintf(age, sizeof age, "v_oa stale (%.2f s of sim time old)",
                      now_s - oa->second.sim_time_s);
        why = age;
      } else if (seen == estimate_->ugvs.end()) {
        why = "not localized";
      }
      event += "; UGV " + std::to_string(id) + ": " + why;
    }
    r.events.push_back(std::move(event));
    last_active_ = input_.ugv_ids;
  }
  r.active = input_.ugv_ids;
  r.r_world_m.assign(input_.r_world_m.begin(), input_.r_world_m.end());
  r.v_oa_m_s.assign(input_.v_oa_m_s.begin(), input_.v_oa_m_s.end());
  if (config_.virtual_level_camera) {
    const double yaw = std::atan2(R_A(1, 0), R_A(0, 0));
    input_.R_A = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d omega_world = R_A * estimate_->omega_body_rad_s;
    input_.omega_A_body_rad_s = Eigen::Vector3d(0.0, 0.0, omega_world.z());
  } else {
    input_.R_A = R_A;
    input_.omega_A_body_rad_s = estimate_->omega_body_rad_s;
  }

  // Weighting gain: Scheme 2a uses the broadcast; without a fresh one, the conservative choice
  // is to let the UAV take the primary task (Scheme 1).
  control::Mission mission = mission_;
  input_.w_G_broadcast.reset();
  r.w_G_broadcast.reset();
  r.w_G_wall_ns = 0;
  if (mission.scheme == control::Scheme::kScheme2Adaptive) {
    const std::optional<GainInput>* use = &gain_;
    if (config_.gain_from_earlier_ticks && gain_ && !(gain_->sim_time_s < now_s - 1e-9)) {
      use = &gain_before_;
    }
    const std::optional<GainInput>& gain = *use;
    const bool fresh = gain && now_s - gain->sim_time_s <= config_.gain_timeout_s;
    if (fresh) {
      input_.w_G_broadcast = gain->w_g;
      r.w_G_broadcast = gain->w_g;
      r.w_G_wall_ns = gain->wall_time_ns;
      if (gain_fallback_reported_) {
        r.events.push_back("weighting gain is back: Scheme 2 with adaptive W again");
        gain_fallback_reported_ = false;
      }
    } else {
      mission.scheme = control::Scheme::kScheme1;
      r.flags |= kFlagStaleGain;
      if (!gain_fallback_reported_) {
        r.events.push_back(
            "weighting gain stale or missing: falling back to Scheme 1 (the UAV "
            "takes the primary task)");
        gain_fallback_reported_ = true;
      }
    }
  }
  r.scheme_used = mission.scheme;

  const control::StepOutput& out = controller_->update(input_, mission);
  r.output = &out;
  if (out.status != control::Status::kOk) {
    safe(r, 0);
  } else {
    r.v_A_m_s = out.v_A_m_s;
    bool saturated = false;
    scale_to(r.v_A_m_s, config_.max_uav_speed_m_s, saturated);
    for (const auto& u : out.ugvs) {
      for (auto& [id, v] : r.ugv_commands) {
        if (id == u.id) {
          v = u.v_m_s;
          scale_to(v, config_.max_ugv_speed_m_s, saturated);
        }
      }
    }
    if (saturated) r.flags |= kFlagSaturated;
    if (out.diagnostics.damping_active) r.flags |= kFlagDamping;
  }
  r.cycle_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return &r;
}

}  // namespace coop::controller
