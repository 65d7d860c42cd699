#include "coop/control/formation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace coop::control {
namespace {

/// Smallest eigenvalue of a symmetric 2x2 matrix (control.md 7.5).
double min_eigenvalue(const Eigen::Matrix2d& c) {
  const double mean = 0.5 * (c(0, 0) + c(1, 1));
  const double half_diff = 0.5 * (c(0, 0) - c(1, 1));
  return mean - std::hypot(half_diff, c(0, 1));
}

}  // namespace

void FormationTask::reserve(std::size_t capacity) {
  d_m.reserve(capacity);
  a_m2.reserve(capacity);
  e_s_m2.reserve(capacity);
  v_Gs_m_s.reserve(capacity);
}

void compute_formation(const Vector3dList& r_world_m, const FormationGains& gains,
                       FormationTask& task) {
  const std::size_t n = r_world_m.size();
  task.d_m.resize(n);
  task.a_m2.resize(n);
  task.e_s_m2.resize(n);
  task.v_Gs_m_s.assign(n, Eigen::Vector2d::Zero());
  task.e_s_norm_m2 = 0.0;
  task.eta_m2 = 0.0;
  task.lambda2_m2 = 0.0;
  task.damping_active = false;
  task.solved = true;
  if (n == 0) {
    return;
  }
  const double nd = static_cast<double>(n);
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& r : r_world_m) {
    mu += r.head<2>();
  }
  mu /= nd;

  // 7.1 and the undamped sums of 7.4: S = sum_i d_i d_i^T / a_i, g = sum_i (b_i / a_i) d_i.
  const double r2 = gains.radius_m * gains.radius_m;
  Eigen::Matrix2d s_undamped = Eigen::Matrix2d::Zero();
  Eigen::Vector2d g_undamped = Eigen::Vector2d::Zero();
  double min_a = std::numeric_limits<double>::infinity();
  double sum_e2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d d = r_world_m[i].head<2>() - mu;
    const double a = d.squaredNorm();
    const double e_s = r2 - a;
    task.d_m[i] = d;
    task.a_m2[i] = a;
    task.e_s_m2[i] = e_s;
    sum_e2 += e_s * e_s;
    min_a = std::min(min_a, a);
    if (a > 0.0) {
      s_undamped.noalias() += (d / a) * d.transpose();
      g_undamped += (gains.k_s_1_s * e_s / a) * d;
    }
  }
  task.e_s_norm_m2 = std::sqrt(sum_e2);

  // 7.5: eta = 4 min_i a_i lambda_min(C) / N with the undamped capacitance C = N I - S.
  const Eigen::Matrix2d c_undamped = nd * Eigen::Matrix2d::Identity() - s_undamped;
  const double lambda_min_c = min_eigenvalue(c_undamped);
  task.eta_m2 = min_a > 0.0 ? std::max(0.0, 4.0 * min_a * lambda_min_c / nd) : 0.0;
  const double eps2 = gains.epsilon_m * gains.epsilon_m;
  if (task.eta_m2 < eps2) {
    task.lambda2_m2 = gains.lambda_max_m * gains.lambda_max_m * (1.0 - task.eta_m2 / eps2);
  }
  task.damping_active = task.lambda2_m2 > 0.0;

  // 7.4 steps 1-4 (damped sums recomputed only when lambda > 0).
  const double shift = 0.25 * task.lambda2_m2;
  Eigen::Matrix2d c = c_undamped;
  Eigen::Vector2d g = g_undamped;
  if (task.damping_active) {
    c = nd * Eigen::Matrix2d::Identity();
    g.setZero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& d = task.d_m[i];
      const double a_damped = task.a_m2[i] + shift;
      c.noalias() -= (d / a_damped) * d.transpose();
      g += (gains.k_s_1_s * task.e_s_m2[i] / a_damped) * d;
    }
  } else if (!(min_a > 0.0) || !(lambda_min_c > 0.0)) {
    task.solved = false;
    return;
  }
  const double det_c = c.determinant();
  if (!(det_c > 0.0)) {
    task.solved = false;
    return;
  }
  Eigen::Matrix2d c_inv;
  c_inv << c(1, 1), -c(0, 1), -c(1, 0), c(0, 0);
  const Eigen::Vector2d t = (c_inv / det_c) * g;

  // Steps 5-6: y_i = (z_i + d_i^T t / a'_i) / 4, u_i = y_i d_i, v_Gs,i = 2 (u_i - mean_j u_j).
  Eigen::Vector2d u_mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& d = task.d_m[i];
    const double a_damped = task.a_m2[i] + shift;
    const double y = 0.25 * (gains.k_s_1_s * task.e_s_m2[i] + d.dot(t)) / a_damped;
    task.v_Gs_m_s[i] = y * d;
    u_mean += task.v_Gs_m_s[i];
  }
  u_mean /= nd;
  for (Eigen::Vector2d& v : task.v_Gs_m_s) {
    v = 2.0 * (v - u_mean);
  }
}

void apply_J_phi(const Vector2dList& d_m, const Vector2dList& v_m_s, std::vector<double>& out) {
  const std::size_t n = d_m.size();
  out.resize(n);
  if (n == 0) {
    return;
  }
  Eigen::Vector2d v_mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& v : v_m_s) {
    v_mean += v;
  }
  v_mean /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = 2.0 * d_m[i].dot(v_m_s[i] - v_mean);
  }
}

}  // namespace coop::control
