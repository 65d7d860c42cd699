#include "coop/control/generalized_inverse.hpp"

#include <algorithm>

#include <Eigen/Cholesky>

namespace coop::control {

Eigen::Vector3d primary_rhs(const PrimaryTask& task, const Eigen::Vector3d& k_p_1_s,
                            const Eigen::Vector3d& omega_A_body_rad_s) {
  return k_p_1_s.cwiseProduct(task.e_p) - task.J_omega * omega_A_body_rad_s;
}

void solve_scheme1(const PrimaryTask& task, const Eigen::Vector3d& b, Eigen::Vector3d& v_A_p,
                   Vector2dList& v_G_p) {
  v_A_p.noalias() = task.J_pA_inv * b;
  v_G_p.assign(task.size(), Eigen::Vector2d::Zero());
}

bool solve_scheme2(const PrimaryTask& task, const Eigen::Vector3d& w_A, double w_G,
                   const Eigen::Vector3d& b, Eigen::Vector3d& v_A_p, Vector2dList& v_G_p) {
  const std::size_t n = task.size();
  v_G_p.assign(n, Eigen::Vector2d::Zero());
  v_A_p.setZero();
  // Lambda = J_pA W_A^-1 J_pA^T + (1/w_G) sum_i J_pG,i J_pG,i^T (section 6.2).
  const Eigen::Vector3d w_A_inv = w_A.cwiseInverse();
  Eigen::Matrix3d sum_g = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    sum_g.noalias() += task.J_pG[i] * task.J_pG[i].transpose();
  }
  const Eigen::Matrix3d lambda =
      task.J_pA * w_A_inv.asDiagonal() * task.J_pA.transpose() + sum_g / w_G;
  const Eigen::LLT<Eigen::Matrix3d> llt(lambda);
  if (llt.info() != Eigen::Success) {
    return false;
  }
  const Eigen::Vector3d nu = llt.solve(b);
  v_A_p = w_A_inv.cwiseProduct(task.J_pA.transpose() * nu);
  const double w_G_inv = 1.0 / w_G;
  for (std::size_t i = 0; i < n; ++i) {
    v_G_p[i].noalias() = w_G_inv * (task.J_pG[i].transpose() * nu);
  }
  return true;
}

double adaptive_ugv_weight(double k_oa_s_m, const Vector2dList& v_oa_m_s) {
  double max_norm = 0.0;
  for (const Eigen::Vector2d& v : v_oa_m_s) {
    max_norm = std::max(max_norm, v.norm());
  }
  return 1.0 + k_oa_s_m * max_norm;
}

Eigen::Vector3d compensation_velocity(const PrimaryTask& task, const Vector2dList& u_m_s) {
  return -(task.J_pA_inv * apply_J_pG(task, u_m_s));
}

}  // namespace coop::control
