#include "coop/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "coop/control/generalized_inverse.hpp"
#include "step_guards.hpp"

namespace coop::control {
namespace {

/// Largest capacity a configuration accepts (a typo guard, not a design limit).
constexpr std::size_t kMaxCapacity = std::size_t{1} << 20;

constexpr const char* kFinitePositive = "must be finite and > 0";
constexpr const char* kFiniteNonNegative = "must be finite and >= 0";

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }

template <typename Derived>
std::optional<ParameterError> check_positive(const Eigen::MatrixBase<Derived>& v,
                                             const char* name) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!finite_positive(v(i))) {
      return ParameterError{name, kFinitePositive, v(i)};
    }
  }
  return std::nullopt;
}

template <typename Derived>
std::optional<ParameterError> check_finite(const Eigen::MatrixBase<Derived>& v, const char* name) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      return ParameterError{name, "must be finite", v(i)};
    }
  }
  return std::nullopt;
}

std::optional<ParameterError> check_scalar(bool ok, const char* name, const char* rule,
                                           double value) {
  if (ok) {
    return std::nullopt;
  }
  return ParameterError{name, rule, value};
}

bool is_rotation(const Eigen::Matrix3d& r, double tolerance) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).norm() <= tolerance &&
         r.determinant() > 0.0;
}

void copy_primary_diagnostics(const PrimaryTask& task, StepOutput& output) {
  StepDiagnostics& diag = output.diagnostics;
  diag.e_p = task.e_p;
  diag.e_p_norm = task.e_p.norm();
  diag.sigma = task.sigma;
  diag.gamma = task.gamma;
  diag.det_J_pA = task.det_J_pA;
  diag.var_rho = task.var_rho;
  diag.min_depth_m = task.min_depth_m;
  diag.max_abs_s = task.max_abs_s;
  diag.hover_fast_path = task.hover_fast_path;
  for (std::size_t i = 0; i < output.ugvs.size(); ++i) {
    output.ugvs[i].s = task.s[i];
    output.ugvs[i].depth_m = task.depth_m[i];
  }
}

void clear_formation(std::size_t n, FormationTask& task) {
  task.d_m.assign(n, Eigen::Vector2d::Zero());
  task.a_m2.assign(n, 0.0);
  task.e_s_m2.assign(n, 0.0);
  task.v_Gs_m_s.assign(n, Eigen::Vector2d::Zero());
  task.e_s_norm_m2 = 0.0;
  task.eta_m2 = 0.0;
  task.lambda2_m2 = 0.0;
  task.damping_active = false;
  task.solved = true;
}

std::string describe(const ParameterError& error) {
  std::ostringstream text;
  text.precision(17);
  text << "coop::control: invalid parameter '" << error.parameter << "' = " << error.value << ": "
       << error.requirement;
  return text.str();
}

}  // namespace

std::optional<ParameterError> check_mission(const Mission& m) {
  if (auto e = check_finite(m.sigma_star, "mission.sigma_star")) return e;
  if (auto e = check_scalar(finite_positive(m.gamma_star), "mission.gamma_star", kFinitePositive,
                            m.gamma_star)) {
    return e;
  }
  if (auto e =
          check_scalar(std::isfinite(m.formation_radius_m) && m.formation_radius_m >= 0.0,
                       "mission.formation_radius_m", kFiniteNonNegative, m.formation_radius_m)) {
    return e;
  }
  if (auto e = check_scalar(!m.formation_enabled || m.formation_radius_m > 0.0,
                            "mission.formation_radius_m",
                            "must be > 0 when the formation is enabled", m.formation_radius_m)) {
    return e;
  }
  if (auto e = check_finite(m.v_nav_m_s, "mission.v_nav_m_s")) return e;
  if (auto e = check_positive(m.k_p_1_s, "mission.k_p_1_s")) return e;
  if (auto e =
          check_scalar(finite_positive(m.k_s_1_s), "mission.k_s_1_s", kFinitePositive, m.k_s_1_s)) {
    return e;
  }
  const bool scheme_known = m.scheme == Scheme::kScheme1 || m.scheme == Scheme::kScheme2 ||
                            m.scheme == Scheme::kScheme2Adaptive;
  if (auto e = check_scalar(scheme_known, "mission.scheme", "must be a known scheme",
                            static_cast<double>(m.scheme))) {
    return e;
  }
  if (auto e = check_positive(m.w_A, "mission.w_A")) return e;
  if (auto e = check_scalar(finite_positive(m.w_G), "mission.w_G", kFinitePositive, m.w_G)) {
    return e;
  }
  return check_scalar(std::isfinite(m.k_oa_s_m) && m.k_oa_s_m >= 0.0, "mission.k_oa_s_m",
                      kFiniteNonNegative, m.k_oa_s_m);
}

std::optional<ParameterError> check_params(const ControllerParams& p) {
  if (auto e = check_mission(p.mission)) return e;
  const Guards& g = p.guards;
  if (auto e =
          check_scalar(finite_positive(g.z_min_m), "guards.z_min_m", kFinitePositive, g.z_min_m)) {
    return e;
  }
  if (auto e = check_scalar(finite_positive(g.var_rho_min), "guards.var_rho_min", kFinitePositive,
                            g.var_rho_min)) {
    return e;
  }
  if (auto e =
          check_scalar(finite_positive(g.rotation_tolerance) && g.rotation_tolerance < 1.0,
                       "guards.rotation_tolerance", "must be in (0, 1)", g.rotation_tolerance)) {
    return e;
  }
  if (auto e = check_finite(p.camera.R_BC, "camera.R_BC")) return e;
  if (auto e = check_scalar(is_rotation(p.camera.R_BC, g.rotation_tolerance), "camera.R_BC",
                            "must be a rotation", p.camera.R_BC.determinant())) {
    return e;
  }
  if (auto e = check_finite(p.camera.t_BC_m, "camera.t_BC_m")) return e;
  if (auto e = check_scalar(finite_positive(p.damping_epsilon_fraction), "damping_epsilon_fraction",
                            kFinitePositive, p.damping_epsilon_fraction)) {
    return e;
  }
  if (auto e = check_scalar(finite_positive(p.damping_lambda_max_fraction),
                            "damping_lambda_max_fraction", kFinitePositive,
                            p.damping_lambda_max_fraction)) {
    return e;
  }
  return check_scalar(p.capacity <= kMaxCapacity, "capacity", "must be <= 2^20",
                      static_cast<double>(p.capacity));
}

ControllerConfig::ControllerConfig(const ControllerParams& params) : params_(params) {
  if (const auto error = check_params(params_)) {
    throw std::invalid_argument(describe(*error));
  }
}

void StepInput::reserve(std::size_t capacity) {
  ugv_ids.reserve(capacity);
  r_world_m.reserve(capacity);
  v_oa_m_s.reserve(capacity);
}

void ControlWorkspace::reserve(std::size_t capacity) {
  primary.reserve(capacity);
  formation.reserve(capacity);
  v_G_primary_m_s.reserve(capacity);
  v_oa_m_s.reserve(capacity);
  v_G_applied_m_s.reserve(capacity);
  capacity_ = std::max(capacity_, capacity);
}

namespace detail {

void prepare_output(const StepInput& input, std::size_t n, StepOutput& output) {
  output.status = Status::kOk;
  output.message = "";
  output.bad_parameter = "";
  output.offending_ugv = -1;
  output.v_A_m_s.setZero();
  output.v_A_primary_m_s.setZero();
  output.v_A_formation_m_s.setZero();
  output.v_A_oa_m_s.setZero();
  output.v_A_nav_m_s.setZero();
  output.v_nav_m_s.setZero();
  output.diagnostics = StepDiagnostics{};
  output.ugvs.resize(n);
  const bool have_ids = input.ugv_ids.size() == n;
  for (std::size_t i = 0; i < n; ++i) {
    output.ugvs[i] = UgvOutput{};
    output.ugvs[i].id = have_ids ? input.ugv_ids[i] : static_cast<std::uint32_t>(i);
  }
}

InputCheck check_step_input(const ControllerConfig& config, const StepInput& input,
                            const Mission*& mission) {
  mission = input.mission != nullptr ? input.mission : &config.mission();
  if (input.mission != nullptr) {
    if (const auto error = check_mission(*input.mission)) {
      return {Status::kBadMission, error->requirement, error->parameter, -1};
    }
  }
  const std::size_t n = input.r_world_m.size();
  if (!input.ugv_ids.empty() && input.ugv_ids.size() != n) {
    return {Status::kBadInput, "ugv_ids and r_world_m differ in length", "", -1};
  }
  if (!input.v_oa_m_s.empty() && input.v_oa_m_s.size() != n) {
    return {Status::kBadInput, "v_oa_m_s and r_world_m differ in length", "", -1};
  }
  if (!input.R_A.allFinite()) {
    return {Status::kBadInput, "R_A is not finite", "", -1};
  }
  if (!input.omega_A_body_rad_s.allFinite()) {
    return {Status::kBadInput, "omega_A is not finite", "", -1};
  }
  if (input.w_G_broadcast && !finite_positive(*input.w_G_broadcast)) {
    return {Status::kBadInput, "broadcast w_G must be finite and > 0", "", -1};
  }
  if (!is_rotation(input.R_A, config.params().guards.rotation_tolerance)) {
    return {Status::kBadInput, "R_A is not a rotation", "", -1};
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!input.r_world_m[i].allFinite()) {
      return {Status::kBadInput, "r_i is not finite", "", static_cast<int>(i)};
    }
  }
  for (std::size_t i = 0; i < input.v_oa_m_s.size(); ++i) {
    if (!input.v_oa_m_s[i].allFinite()) {
      return {Status::kBadInput, "v_oa_i is not finite", "", static_cast<int>(i)};
    }
  }
  if (n < 2) {
    return {Status::kTooFewUgvs, "the primary task needs N >= 2 UGVs", "", -1};
  }
  return {};
}

void make_safe(Status status, const char* message, int offending_ugv, StepOutput& output) {
  output.status = status;
  output.message = message;
  output.offending_ugv = offending_ugv;
  output.v_A_m_s.setZero();
  output.v_A_primary_m_s.setZero();
  output.v_A_formation_m_s.setZero();
  output.v_A_oa_m_s.setZero();
  output.v_A_nav_m_s.setZero();
  output.v_nav_m_s.setZero();
  const auto clean = [](auto& value) {
    if (!value.allFinite()) value.setZero();
  };
  const auto clean_scalar = [](double& value) {
    if (!std::isfinite(value)) value = 0.0;
  };
  for (UgvOutput& ugv : output.ugvs) {
    ugv.v_m_s.setZero();
    ugv.v_primary_m_s.setZero();
    ugv.v_formation_m_s.setZero();
    clean(ugv.s);
    clean_scalar(ugv.depth_m);
    clean_scalar(ugv.formation_error_m2);
  }
  StepDiagnostics& d = output.diagnostics;
  clean(d.e_p);
  clean(d.sigma);
  clean(d.w_A);
  for (double* value :
       {&d.e_p_norm, &d.e_s_norm_m2, &d.gamma, &d.w_G, &d.eta_m2, &d.lambda2_m2, &d.det_J_pA,
        &d.var_rho, &d.cond_J_pA, &d.min_depth_m, &d.max_abs_s, &d.p1_residual}) {
    clean_scalar(*value);
  }
}

bool output_is_finite(const StepOutput& output) {
  bool ok = output.v_A_m_s.allFinite() && output.v_A_primary_m_s.allFinite() &&
            output.v_A_formation_m_s.allFinite() && output.v_A_oa_m_s.allFinite() &&
            output.v_A_nav_m_s.allFinite() && output.v_nav_m_s.allFinite();
  for (const UgvOutput& ugv : output.ugvs) {
    ok = ok && ugv.v_m_s.allFinite() && ugv.v_primary_m_s.allFinite() &&
         ugv.v_formation_m_s.allFinite() && ugv.s.allFinite() && std::isfinite(ugv.depth_m) &&
         std::isfinite(ugv.formation_error_m2);
  }
  const StepDiagnostics& d = output.diagnostics;
  ok = ok && d.e_p.allFinite() && d.sigma.allFinite() && d.w_A.allFinite();
  for (double value :
       {d.e_p_norm, d.e_s_norm_m2, d.gamma, d.w_G, d.eta_m2, d.lambda2_m2, d.det_J_pA, d.var_rho,
        d.cond_J_pA, d.min_depth_m, d.max_abs_s, d.p1_residual}) {
    ok = ok && std::isfinite(value);
  }
  return ok;
}

}  // namespace detail

void control_step(const ControllerConfig& config, const StepInput& input,
                  ControlWorkspace& workspace, StepOutput& output) {
  const std::size_t n = input.r_world_m.size();
  const bool grew = n > workspace.capacity();
  if (grew) {
    workspace.reserve(n);
  }
  detail::prepare_output(input, n, output);
  output.diagnostics.capacity_exceeded = grew;

  // Step 1: validate (section 12).
  const Mission* mission_in_use = nullptr;
  const detail::InputCheck check = detail::check_step_input(config, input, mission_in_use);
  if (check.status != Status::kOk) {
    output.bad_parameter = check.bad_parameter;
    detail::make_safe(check.status, check.message, check.offending_ugv, output);
    return;
  }
  const Mission& mission = *mission_in_use;
  const ControllerParams& params = config.params();

  // Steps 2-4: projection, Jacobian blocks, J_pA^-1.
  PrimaryTask& task = workspace.primary;
  const Status primary_status =
      compute_primary_task(input.r_world_m, input.R_A, params.camera, mission.sigma_star,
                           mission.gamma_star, params.guards, params.use_hover_fast_path, task);
  copy_primary_diagnostics(task, output);
  if (primary_status != Status::kOk) {
    const char* message = primary_status == Status::kBehindCamera
                              ? "a UGV is behind or at the camera plane (Z <= z_min)"
                              : "UGVs coincident in the image (Var_rho(s) < var_rho_min)";
    detail::make_safe(primary_status, message, task.offending_index, output);
    return;
  }

  const bool has_oa = !input.v_oa_m_s.empty();
  if (!has_oa) {
    workspace.v_oa_m_s.assign(n, Eigen::Vector2d::Zero());
  }
  const Vector2dList& v_oa = has_oa ? input.v_oa_m_s : workspace.v_oa_m_s;

  // Step 5: b = K_p e_p - J_omega omega_A.
  const Eigen::Vector3d b = primary_rhs(task, mission.k_p_1_s, input.omega_A_body_rad_s);

  // Step 6: formation (section 7).
  FormationTask& formation = workspace.formation;
  if (mission.formation_enabled) {
    const double radius = mission.formation_radius_m;
    const FormationGains gains{radius, mission.k_s_1_s, params.damping_epsilon_fraction * radius,
                               params.damping_lambda_max_fraction * radius};
    compute_formation(input.r_world_m, gains, formation);
  } else {
    clear_formation(n, formation);
  }

  // Step 7: primary share (section 6).
  Eigen::Vector3d v_A_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_A_used = Eigen::Vector3d::Zero();
  double w_G_used = 0.0;
  bool solved = true;
  switch (mission.scheme) {
    case Scheme::kScheme1:
      solve_scheme1(task, b, v_A_p, workspace.v_G_primary_m_s);
      break;
    case Scheme::kScheme2:
      w_A_used = mission.w_A;
      w_G_used = mission.w_G;
      solved = solve_scheme2(task, w_A_used, w_G_used, b, v_A_p, workspace.v_G_primary_m_s);
      break;
    case Scheme::kScheme2Adaptive:
      w_A_used = Eigen::Vector3d::Ones();
      w_G_used =
          input.w_G_broadcast ? *input.w_G_broadcast : adaptive_ugv_weight(mission.k_oa_s_m, v_oa);
      solved = solve_scheme2(task, w_A_used, w_G_used, b, v_A_p, workspace.v_G_primary_m_s);
      break;
  }
  if (!solved) {
    detail::make_safe(Status::kDegenerate, "Lambda is not positive definite", -1, output);
    return;
  }

  // Step 8: compensation of v_Gs and v_oa on the UAV (eq. 7, section 8.1).
  const Eigen::Vector3d v_A_s = mission.formation_enabled
                                    ? compensation_velocity(task, formation.v_Gs_m_s)
                                    : Eigen::Vector3d::Zero();
  const Eigen::Vector3d v_A_oa =
      has_oa ? compensation_velocity(task, v_oa) : Eigen::Vector3d::Zero();

  // Step 9: assemble; step 10: the P1 residual over the applied velocities v_Gi + v_oa,i.
  const Eigen::Vector2d& v_nav = mission.v_nav_m_s;
  output.v_A_primary_m_s = v_A_p;
  output.v_A_formation_m_s = v_A_s;
  output.v_A_oa_m_s = v_A_oa;
  output.v_A_nav_m_s << v_nav, 0.0;
  output.v_nav_m_s = v_nav;
  output.v_A_m_s = v_A_p + v_A_s + v_A_oa + output.v_A_nav_m_s;
  Eigen::Vector3d residual = task.J_pA * output.v_A_m_s + task.J_omega * input.omega_A_body_rad_s -
                             mission.k_p_1_s.cwiseProduct(task.e_p);
  for (std::size_t i = 0; i < n; ++i) {
    UgvOutput& ugv = output.ugvs[i];
    ugv.v_primary_m_s = workspace.v_G_primary_m_s[i];
    ugv.v_formation_m_s = formation.v_Gs_m_s[i];
    ugv.v_m_s = ugv.v_primary_m_s + ugv.v_formation_m_s + v_nav;
    ugv.formation_error_m2 = formation.e_s_m2[i];
    residual.noalias() += task.J_pG[i] * (ugv.v_m_s + v_oa[i]);
  }

  StepDiagnostics& diag = output.diagnostics;
  diag.e_s_norm_m2 = formation.e_s_norm_m2;
  diag.w_A = w_A_used;
  diag.w_G = w_G_used;
  diag.eta_m2 = formation.eta_m2;
  diag.lambda2_m2 = formation.lambda2_m2;
  diag.damping_active = formation.damping_active;
  diag.formation_active = mission.formation_enabled;
  diag.cond_J_pA = task.J_pA.norm() * task.J_pA_inv.norm();
  diag.p1_residual = residual.cwiseAbs().maxCoeff();

  if (!detail::output_is_finite(output)) {
    detail::make_safe(Status::kDegenerate, "non-finite result", -1, output);
  }
}

MultiTaskController::MultiTaskController(const ControllerParams& params)
    : config_(params), workspace_(config_), output_(config_.params().capacity) {}

const StepOutput& MultiTaskController::step(const StepInput& input) {
  control_step(config_, input, workspace_, output_);
  return output_;
}

}  // namespace coop::control
