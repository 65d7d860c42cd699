/// @file
/// Primary visual task (control.md sections 2-5): image points s_i, centroid sigma, variance
/// gamma, error e_p and the Jacobians of d(sigma; gamma)/dt = J_pA v_A + sum_i J_pG,i v_Gi +
/// J_omega omega_A, in O(N). J_pG is kept as N blocks of 3x2 and never formed densely.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "coop/control/camera.hpp"
#include "coop/control/types.hpp"

namespace coop::control {

/// 3x2 block J_pG,i of one UGV (control.md 3.3).
using Matrix32d = Eigen::Matrix<double, 3, 2>;

/// Primary-task quantities of one cycle. Per-UGV vectors have N entries, in input order.
/// reserve() once; the compute functions then do not allocate for N <= capacity.
struct PrimaryTask {
  Vector2dList s;               ///< normalized image points s_i (control.md 1.3)
  std::vector<double> depth_m;  ///< Z_i, depth along the optical axis, m
  std::vector<Matrix32d> J_pG;  ///< J_pG,i = -H_i E, 3x2 each (3.3); units 1/m

  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();  ///< centroid of the s_i (section 2)
  double gamma = 0.0;                               ///< mean squared distance to sigma (section 2)
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();    ///< (sigma* - sigma; gamma* - gamma)
  Eigen::Matrix3d J_pA = Eigen::Matrix3d::Zero();   ///< sum_i H_i, w.r.t. world v_A, 1/m (3.3)
  Eigen::Matrix3d J_pA_inv = Eigen::Matrix3d::Zero();  ///< its inverse (closed form at hover)
  Eigen::Matrix3d J_omega = Eigen::Matrix3d::Zero();   ///< sum_i K_i, w.r.t. body omega_A (3.3)
  double det_J_pA = 0.0;         ///< 2 rho_bar^3 Var_rho(s) (section 5), > 0 when valid
  double var_rho = 0.0;          ///< Var_rho(s), the rho-weighted image variance (section 5)
  double min_depth_m = 0.0;      ///< min_i Z_i
  double max_abs_s = 0.0;        ///< max_i max(|s_i,x|, |s_i,y|), a field-of-view indicator
  int offending_index = -1;      ///< UGV that triggered kBehindCamera, else -1
  bool hover_fast_path = false;  ///< computed by the section 4 closed forms

  /// Reserves the per-UGV vectors for `capacity` UGVs.
  void reserve(std::size_t capacity);
  /// Number of UGVs of the last computation.
  std::size_t size() const { return s.size(); }
};

/// Section 3, any attitude R_A (body -> world, FLU) and any camera extrinsics.
/// r_world_m[i] = P_i - p_C in world axes, m. Fills `task` and returns kOk, or
/// kTooFewUgvs (N < 2), kBehindCamera (some Z_i <= guards.z_min_m) or kDegenerate
/// (Var_rho(s) < guards.var_rho_min); on error the Jacobians are left unspecified.
/// Inputs must be finite and R_A a rotation (control_step() checks that first).
Status compute_primary_task_general(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                                    const CameraExtrinsics& camera,
                                    const Eigen::Vector2d& sigma_star, double gamma_star,
                                    const Guards& guards, PrimaryTask& task);

/// True when the section 4 closed forms are exact: default downward camera with t_BC = 0,
/// R_A = Rz(psi) (level to 1e-12), and all points at one depth Z_i = -r_i,z (to 1e-12 relative).
bool hover_fast_path_applies(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                             const CameraExtrinsics& camera);

/// Section 4 (level hover, any yaw): the same outputs as compute_primary_task_general() by the
/// closed forms, including J_pA^-1. Returns kBadInput if hover_fast_path_applies() is false;
/// otherwise the same statuses as the general form.
Status compute_primary_task_hover(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                                  const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                                  double gamma_star, const Guards& guards, PrimaryTask& task);

/// Hover closed form when it applies (and `allow_fast_path`), otherwise the general form.
Status compute_primary_task(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                            const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                            double gamma_star, const Guards& guards, bool allow_fast_path,
                            PrimaryTask& task);

/// sum_i J_pG,i u_i for one horizontal velocity u_i per UGV (m/s); O(N). u.size() == N.
Eigen::Vector3d apply_J_pG(const PrimaryTask& task, const Vector2dList& u);

}  // namespace coop::control
