/// @file
/// Secondary task: formation around the UGV centroid (control.md section 7). The damped
/// least-squares solution v_Gs = J_phi^T (J_phi J_phi^T + lambda^2 I)^-1 K_s e_s is computed in
/// O(N) with the rank-2 Woodbury identity (7.4) and the variable damping rule (7.5).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "coop/control/types.hpp"

namespace coop::control {

/// Parameters of the formation solve (control.md 7.4, 7.5).
struct FormationGains {
  double radius_m = 0.5;       ///< desired distance R of every UGV to the centroid, m
  double k_s_1_s = 1.0;        ///< K_s = k_s I, 1/s
  double epsilon_m = 0.05;     ///< damping turns on when eta < epsilon^2 (default 0.1 R)
  double lambda_max_m = 0.05;  ///< lambda^2 = lambda_max^2 (1 - eta / epsilon^2) below it
};

/// Formation quantities of one cycle; per-UGV vectors have N entries in input order.
struct FormationTask {
  Vector2dList d_m;             ///< d_i = x_i - mu, m
  std::vector<double> a_m2;     ///< a_i = ||d_i||^2, m^2
  std::vector<double> e_s_m2;   ///< e_s,i = R^2 - a_i, m^2
  Vector2dList v_Gs_m_s;        ///< v_Gs,i, m/s; sums to zero (P4)
  double e_s_norm_m2 = 0.0;     ///< ||e_s||
  double eta_m2 = 0.0;          ///< conditioning indicator eta of (7.2), <= sigma_min(J_phi)^2
  double lambda2_m2 = 0.0;      ///< damping lambda^2 used
  bool damping_active = false;  ///< lambda^2 > 0
  bool solved = false;          ///< false: the capacitance was singular, v_Gs set to zero

  /// Reserves the per-UGV vectors for `capacity` UGVs.
  void reserve(std::size_t capacity);
};

/// Offsets d_i from r_i (world axes, m; x_i - mu = (r_i)_xy - mean_j (r_j)_xy, section 1.2),
/// e_s, eta, lambda^2 and v_Gs by the O(N) algorithm of 7.4. N = 0 or 1 gives v_Gs = 0.
/// Does not allocate for N within the reserved capacity.
void compute_formation(const Vector3dList& r_world_m, const FormationGains& gains,
                       FormationTask& task);

/// out_i = (J_phi v)_i = 2 d_i^T (v_i - mean_j v_j) (7.1), O(N); the rate of phi_i = ||d_i||^2.
void apply_J_phi(const Vector2dList& d_m, const Vector2dList& v_m_s, std::vector<double>& out);

}  // namespace coop::control
