/// @file
/// Generalized inverses of J_p for the primary task (control.md section 6) and the compensation
/// of added UGV velocities (section 8.1). All O(N) on the blocks of a PrimaryTask.
#pragma once

#include <Eigen/Core>

#include "coop/control/primary_task.hpp"
#include "coop/control/types.hpp"

namespace coop::control {

/// b = K_p e_p - J_omega omega_A (eq. 2). k_p in 1/s, omega_A in body axes, rad/s.
Eigen::Vector3d primary_rhs(const PrimaryTask& task, const Eigen::Vector3d& k_p_1_s,
                            const Eigen::Vector3d& omega_A_body_rad_s);

/// Scheme 1 (6.1, eq. 3): v_A,p = J_pA^-1 b, v_G,p = 0. v_G_p is resized to N.
void solve_scheme1(const PrimaryTask& task, const Eigen::Vector3d& b, Eigen::Vector3d& v_A_p,
                   Vector2dList& v_G_p);

/// Scheme 2 (6.2, eq. 4): v_p = W^-1 J_p^T (J_p W^-1 J_p^T)^-1 b with W = diag(w_A, w_G 1_2N),
/// through the 3x3 matrix Lambda; O(N). Weights must be > 0. Returns false (outputs zero) if
/// the Cholesky factorization of Lambda fails. v_G_p is resized to N.
bool solve_scheme2(const PrimaryTask& task, const Eigen::Vector3d& w_A, double w_G,
                   const Eigen::Vector3d& b, Eigen::Vector3d& v_A_p, Vector2dList& v_G_p);

/// Adaptive UGV weight (6.3): w_G = 1 + k_oa max_i ||v_oa,i||, k_oa in s/m, v_oa in m/s.
double adaptive_ugv_weight(double k_oa_s_m, const Vector2dList& v_oa_m_s);

/// UAV velocity that cancels the primary-task effect of an added UGV velocity field u (8.1):
/// v_A,u = -J_pA^-1 sum_i J_pG,i u_i, so J_pA v_A,u + J_pG u = 0. u.size() == N.
Eigen::Vector3d compensation_velocity(const PrimaryTask& task, const Vector2dList& u_m_s);

}  // namespace coop::control
