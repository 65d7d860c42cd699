/// @file
/// The full multi-task control step (control.md section 9): primary task through Scheme 1, 2
/// or 2a, formation task, compensation of the formation and obstacle-avoidance terms on the
/// UAV (eq. 7), navigation drift, guards (section 12) and diagnostics.
///
/// Pinocchio style: ControllerConfig is immutable and validated at construction;
/// ControlWorkspace holds every per-UGV buffer, reserved once for a capacity, so that
/// control_step() performs no heap allocation for N <= capacity.
///
/// Command convention: v_A and every v_Gi are world-frame velocities. The command v_Gi excludes
/// v_oa,i: the UGV adds its own obstacle-avoidance term on board (control.md 8.1 and 14.9).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "coop/control/camera.hpp"
#include "coop/control/formation.hpp"
#include "coop/control/primary_task.hpp"
#include "coop/control/types.hpp"

namespace coop::control {

/// Mission settings (control.md section 9). Units: 1/s for gains, m and m/s otherwise.
struct Mission {
  Eigen::Vector2d sigma_star = Eigen::Vector2d::Zero();  ///< desired image centroid
  double gamma_star = 0.0625;                            ///< desired image variance, > 0
  bool formation_enabled = true;                         ///< run the secondary task
  double formation_radius_m = 0.5;                       ///< R, > 0 when the formation is on
  Eigen::Vector2d v_nav_m_s = Eigen::Vector2d::Zero();   ///< navigation drift (world, 8.3)
  Eigen::Vector3d k_p_1_s = Eigen::Vector3d::Ones();     ///< K_p diagonal, each > 0
  double k_s_1_s = 1.0;                                  ///< K_s = k_s I, > 0
  Scheme scheme = Scheme::kScheme2;                      ///< generalized inverse (section 6)
  Eigen::Vector3d w_A = Eigen::Vector3d::Ones();         ///< UAV weights (Scheme 2), each > 0
  double w_G = 1.0;                                      ///< UGV weight (Scheme 2), > 0
  double k_oa_s_m = 0.0;                                 ///< adaptive slope (Scheme 2a), >= 0
};

/// Everything a controller is built from.
struct ControllerParams {
  Mission mission;          ///< default mission; a StepInput may override it per cycle
  CameraExtrinsics camera;  ///< R_BC, t_BC (control.md 1.1)
  Guards guards;            ///< guard thresholds (section 12)
  double damping_epsilon_fraction = 0.1;     ///< epsilon = fraction * R (7.5), > 0
  double damping_lambda_max_fraction = 0.1;  ///< lambda_max = fraction * R (7.5), > 0
  bool use_hover_fast_path = true;           ///< section 4 closed forms when they apply
  std::size_t capacity = 64;                 ///< N for which the workspace is reserved
};

/// A parameter that failed validation: its name (e.g. "mission.k_p_1_s"), the rule it broke
/// and the offending value (the first bad component of a vector).
struct ParameterError {
  const char* parameter;
  const char* requirement;
  double value;
};

/// Checks a mission against the guard table "bad gains/weights" (section 12); no allocation.
std::optional<ParameterError> check_mission(const Mission& mission);

/// Checks all parameters (the mission included); no allocation.
std::optional<ParameterError> check_params(const ControllerParams& params);

/// Immutable, validated controller configuration.
class ControllerConfig {
 public:
  /// Throws std::invalid_argument naming the first invalid parameter and its value.
  explicit ControllerConfig(const ControllerParams& params);

  const ControllerParams& params() const { return params_; }
  const Mission& mission() const { return params_.mission; }

 private:
  ControllerParams params_;
};

/// Inputs of one control step for the N active UGVs (control.md section 9). The caller owns
/// the vectors; reserve() them once and refill them each cycle.
struct StepInput {
  std::vector<std::uint32_t> ugv_ids;  ///< N ids, copied to the output; empty = ids 0..N-1
  Vector3dList r_world_m;              ///< r_i = P_i - p_C, world axes, m (1.2)
  Vector2dList v_oa_m_s;               ///< v_oa,i broadcast by each UGV, world; empty = all zero
  Eigen::Matrix3d R_A = Eigen::Matrix3d::Identity();             ///< UAV attitude, body -> world
  Eigen::Vector3d omega_A_body_rad_s = Eigen::Vector3d::Zero();  ///< gyro rate, body axes
  std::optional<double> w_G_broadcast;  ///< Scheme 2a: use this w_G instead of computing it
  const Mission* mission = nullptr;     ///< per-cycle mission; nullptr = the config's

  /// Reserves the per-UGV vectors.
  void reserve(std::size_t capacity);
};

/// Per-UGV part of the output, in input order.
struct UgvOutput {
  std::uint32_t id = 0;
  Eigen::Vector2d v_m_s = Eigen::Vector2d::Zero();  ///< command v_Gi = v_Gi,p + v_Gs,i + v_nav
  Eigen::Vector2d v_primary_m_s = Eigen::Vector2d::Zero();    ///< v_Gi,p
  Eigen::Vector2d v_formation_m_s = Eigen::Vector2d::Zero();  ///< v_Gs,i
  Eigen::Vector2d s = Eigen::Vector2d::Zero();                ///< image point s_i
  double depth_m = 0.0;                                       ///< Z_i
  double formation_error_m2 = 0.0;                            ///< e_s,i = R^2 - ||d_i||^2
};

/// Diagnostics of one step (control.md section 9, step 10). All finite.
struct StepDiagnostics {
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();  ///< primary error
  double e_p_norm = 0.0;
  double e_s_norm_m2 = 0.0;  ///< ||e_s||, 0 when the formation is off
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
  double gamma = 0.0;
  Eigen::Vector3d w_A = Eigen::Vector3d::Zero();  ///< UAV weights used (0 in Scheme 1)
  double w_G = 0.0;                               ///< UGV weight used (0 in Scheme 1)
  double eta_m2 = 0.0;                            ///< formation conditioning (7.2)
  double lambda2_m2 = 0.0;                        ///< formation damping (7.5)
  double det_J_pA = 0.0;
  double var_rho = 0.0;      ///< Var_rho(s) (section 5)
  double cond_J_pA = 0.0;    ///< ||J_pA||_F ||J_pA^-1||_F (>= the 2-norm condition number)
  double min_depth_m = 0.0;  ///< min_i Z_i
  double max_abs_s = 0.0;    ///< largest |s| component (field of view)
  double p1_residual = 0.0;  ///< max-abs of J_p v_applied + J_omega omega_A - K_p e_p (P1)
  bool damping_active = false;
  bool hover_fast_path = false;
  bool formation_active = false;
  bool capacity_exceeded = false;  ///< N > workspace capacity: this step grew the buffers
};

/// Output of one step. On any status but kOk every velocity is zero (safe command).
struct StepOutput {
  explicit StepOutput(std::size_t capacity = 0) { ugvs.reserve(capacity); }

  Status status = Status::kOk;
  const char* message = "";        ///< static text explaining a non-ok status
  const char* bad_parameter = "";  ///< kBadMission: the parameter's name
  int offending_ugv = -1;          ///< index of the UGV that caused the status, else -1

  Eigen::Vector3d v_A_m_s = Eigen::Vector3d::Zero();          ///< v_A = sum of the four parts below
  Eigen::Vector3d v_A_primary_m_s = Eigen::Vector3d::Zero();  ///< v_A,p
  Eigen::Vector3d v_A_formation_m_s = Eigen::Vector3d::Zero();  ///< v_A,s (compensates v_Gs)
  Eigen::Vector3d v_A_oa_m_s = Eigen::Vector3d::Zero();         ///< v_A,oa (compensates v_oa)
  Eigen::Vector3d v_A_nav_m_s = Eigen::Vector3d::Zero();        ///< E v_nav
  Eigen::Vector2d v_nav_m_s = Eigen::Vector2d::Zero();          ///< v_nav, in every v_Gi
  std::vector<UgvOutput> ugvs;                                  ///< N entries
  StepDiagnostics diagnostics;
};

/// Mutable buffers of control_step(); one per controller, never shared between threads.
struct ControlWorkspace {
  explicit ControlWorkspace(std::size_t capacity = 0) { reserve(capacity); }
  explicit ControlWorkspace(const ControllerConfig& config)
      : ControlWorkspace(config.params().capacity) {}

  /// Reserves every per-UGV buffer for `capacity` UGVs (the only allocation point).
  void reserve(std::size_t capacity);
  std::size_t capacity() const { return capacity_; }

  PrimaryTask primary;      ///< primary-task results of the last step
  FormationTask formation;  ///< formation results of the last step
  Vector2dList v_G_primary_m_s;
  Vector2dList v_oa_m_s;  ///< v_oa used (zeros when the input had none)
  Vector2dList v_G_applied_m_s;

 private:
  std::size_t capacity_ = 0;
};

/// One full control cycle (control.md section 9, steps 1-10) for the scheme of the mission in
/// use. Fills `output`; never throws; never returns a non-finite number. O(N); no heap
/// allocation when N <= workspace.capacity() and output.ugvs has that capacity.
void control_step(const ControllerConfig& config, const StepInput& input,
                  ControlWorkspace& workspace, StepOutput& output);

/// Owns a configuration, its workspace and the last output: the object an agent holds.
class MultiTaskController {
 public:
  /// Throws std::invalid_argument like ControllerConfig.
  explicit MultiTaskController(const ControllerParams& params);

  /// Runs control_step(); the reference stays valid until the next call.
  const StepOutput& step(const StepInput& input);

  const ControllerConfig& config() const { return config_; }
  const ControlWorkspace& workspace() const { return workspace_; }
  const StepOutput& last_output() const { return output_; }

 private:
  ControllerConfig config_;
  ControlWorkspace workspace_;
  StepOutput output_;
};

}  // namespace coop::control
