#include "coop/control/primary_task.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace coop::control {
namespace {

/// Level attitude and equal depths are accepted to this tolerance by the hover fast path.
constexpr double kHoverTolerance = 1e-12;

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

void start(std::size_t n, PrimaryTask& task) {
  task.s.resize(n);
  task.depth_m.resize(n);
  task.J_pG.resize(n);
  task.sigma.setZero();
  task.gamma = 0.0;
  task.e_p.setZero();
  task.J_pA.setZero();
  task.J_pA_inv.setZero();
  task.J_omega.setZero();
  task.det_J_pA = 0.0;
  task.var_rho = 0.0;
  task.min_depth_m = 0.0;
  task.max_abs_s = 0.0;
  task.offending_index = -1;
  task.hover_fast_path = false;
}

/// Records min_i Z_i; returns false (and names the UGV) when it is not beyond z_min.
bool depths_in_front(const Guards& guards, PrimaryTask& task) {
  const auto it = std::min_element(task.depth_m.begin(), task.depth_m.end());
  task.min_depth_m = *it;
  if (*it > guards.z_min_m) {
    return true;
  }
  task.offending_index = static_cast<int>(it - task.depth_m.begin());
  return false;
}

void finish_error(const Eigen::Vector2d& sigma_star, double gamma_star, PrimaryTask& task) {
  task.e_p.head<2>() = sigma_star - task.sigma;
  task.e_p.z() = gamma_star - task.gamma;
}

}  // namespace

void PrimaryTask::reserve(std::size_t capacity) {
  s.reserve(capacity);
  depth_m.reserve(capacity);
  J_pG.reserve(capacity);
}

Status compute_primary_task_general(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                                    const CameraExtrinsics& camera,
                                    const Eigen::Vector2d& sigma_star, double gamma_star,
                                    const Guards& guards, PrimaryTask& task) {
  const std::size_t n = r_world_m.size();
  start(n, task);
  if (n < 2) {
    return Status::kTooFewUgvs;
  }
  const Eigen::Matrix3d R_CW = (R_A * camera.R_BC).transpose();

  // Section 1.3: P_i^C = R_WC^T r_i, s_i = (X_i, Y_i) / Z_i.
  Eigen::Vector2d sum_s = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p_c = R_CW * r_world_m[i];
    task.depth_m[i] = p_c.z();
    task.s[i] = p_c.z() > guards.z_min_m ? Eigen::Vector2d(p_c.head<2>() / p_c.z())
                                         : Eigen::Vector2d::Zero();
    sum_s += task.s[i];
  }
  if (!depths_in_front(guards, task)) {
    return Status::kBehindCamera;
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  task.sigma = sum_s * inv_n;

  // Section 3.2-3.3 in camera axes. With M_i = [I_2, -s_i; 2 delta_i^T, -2 delta_i^T s_i],
  // H_i = -(rho_i / N) M_i R_WC^T, so J_pG,i = (rho_i / N) M_i R_WC^T E and
  // J_pA = -(1/N) (sum_i rho_i M_i) R_WC^T. J_omega accumulates L~_i = L_omega(s_i) -
  // L_v(s_i, Z_i) [t_c]x and is rotated by R_BC^T once.
  const Matrix32d Q = R_CW.leftCols<2>();
  const Eigen::Vector3d t_c = camera.R_BC.transpose() * camera.t_BC_m;
  const bool has_offset = !t_c.isZero(0.0);
  const Eigen::Matrix3d t_c_skew = skew(t_c);
  Eigen::Matrix3d sum_rho_m = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d sum_l = Eigen::Matrix3d::Zero();
  double sum_delta2 = 0.0;
  double sum_rho = 0.0;
  double sum_rho_delta2 = 0.0;
  Eigen::Vector2d sum_rho_delta = Eigen::Vector2d::Zero();
  double max_abs_s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& s = task.s[i];
    const double x = s.x();
    const double y = s.y();
    const double rho = 1.0 / task.depth_m[i];
    const Eigen::Vector2d delta = s - task.sigma;
    const double delta2 = delta.squaredNorm();
    Eigen::Matrix3d m;
    m << 1.0, 0.0, -x, 0.0, 1.0, -y, 2.0 * delta.x(), 2.0 * delta.y(), -2.0 * delta.dot(s);
    task.J_pG[i].noalias() = (rho * inv_n) * m * Q;
    sum_rho_m += rho * m;

    Eigen::Matrix<double, 2, 3> l;
    l << x * y, -(1.0 + x * x), y, 1.0 + y * y, -x * y, -x;
    if (has_offset) {
      l.noalias() += rho * m.topRows<2>() * t_c_skew;
    }
    sum_l.topRows<2>() += l;
    sum_l.row(2).noalias() += 2.0 * delta.transpose() * l;

    sum_delta2 += delta2;
    sum_rho += rho;
    sum_rho_delta += rho * delta;
    sum_rho_delta2 += rho * delta2;
    max_abs_s = std::max(max_abs_s, s.cwiseAbs().maxCoeff());
  }
  task.gamma = sum_delta2 * inv_n;
  task.max_abs_s = max_abs_s;
  task.J_pA.noalias() = (-inv_n * sum_rho_m) * R_CW;
  task.J_omega.noalias() = (inv_n * sum_l) * camera.R_BC.transpose();
  finish_error(sigma_star, gamma_star, task);

  // Section 5: det J_pA = 2 rho_bar (rho_bar q - ||c||^2) = 2 rho_bar^3 Var_rho(s).
  const double rho_bar = sum_rho * inv_n;
  const double q = sum_rho_delta2 * inv_n;
  const Eigen::Vector2d c = sum_rho_delta * inv_n;
  task.var_rho = (rho_bar * q - c.squaredNorm()) / (rho_bar * rho_bar);
  task.det_J_pA = 2.0 * rho_bar * rho_bar * rho_bar * task.var_rho;
  if (!(task.var_rho >= guards.var_rho_min)) {
    return Status::kDegenerate;
  }
  task.J_pA_inv = task.J_pA.inverse();
  return Status::kOk;
}

bool hover_fast_path_applies(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                             const CameraExtrinsics& camera) {
  if (!camera.is_default_downward()) {
    return false;
  }
  const bool level = std::abs(R_A(2, 0)) <= kHoverTolerance &&
                     std::abs(R_A(2, 1)) <= kHoverTolerance &&
                     std::abs(R_A(0, 2)) <= kHoverTolerance &&
                     std::abs(R_A(1, 2)) <= kHoverTolerance && R_A(2, 2) > 0.0;
  if (!level || r_world_m.empty()) {
    return false;
  }
  const double z0 = r_world_m.front().z();
  return std::all_of(r_world_m.begin(), r_world_m.end(), [z0](const Eigen::Vector3d& r) {
    return std::abs(r.z() - z0) <= kHoverTolerance * std::abs(z0);
  });
}

Status compute_primary_task_hover(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                                  const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                                  double gamma_star, const Guards& guards, PrimaryTask& task) {
  const std::size_t n = r_world_m.size();
  start(n, task);
  if (!hover_fast_path_applies(r_world_m, R_A, camera)) {
    return Status::kBadInput;
  }
  task.hover_fast_path = true;
  if (n < 2) {
    return Status::kTooFewUgvs;
  }
  // R_A = Rz(psi): body offsets b = Rz^T r, Z_i = -r_z, s_i = (b_x, -b_y) / Z_i (section 4.1).
  const double c = R_A(0, 0);
  const double sn = R_A(1, 0);
  Eigen::Vector2d sum_s = Eigen::Vector2d::Zero();
  double sum_z = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& r = r_world_m[i];
    const double z = -r.z();
    task.depth_m[i] = z;
    sum_z += z;
    const double b_x = c * r.x() + sn * r.y();
    const double b_y = -sn * r.x() + c * r.y();
    task.s[i] = z > guards.z_min_m ? Eigen::Vector2d(b_x / z, -b_y / z) : Eigen::Vector2d::Zero();
    sum_s += task.s[i];
  }
  if (!depths_in_front(guards, task)) {
    return Status::kBehindCamera;
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  const double h = sum_z * inv_n;
  task.sigma = sum_s * inv_n;

  // J_pG,i = J0_pG,i R2(psi)^T with J0_pG,i = 1/(N h) [1 0; 0 -1; 2 delta_x -2 delta_y] (4.2).
  const double k = inv_n / h;
  double sum_delta2 = 0.0;
  double m_xx = 0.0;
  double m_xy = 0.0;
  double m_yy = 0.0;
  double sum_yq = 0.0;
  double sum_xq = 0.0;
  double max_abs_s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& s = task.s[i];
    const Eigen::Vector2d delta = s - task.sigma;
    const double q = delta.dot(s);
    sum_delta2 += delta.squaredNorm();
    m_xx += s.x() * s.x();
    m_xy += s.x() * s.y();
    m_yy += s.y() * s.y();
    sum_yq += s.y() * q;
    sum_xq += s.x() * q;
    max_abs_s = std::max(max_abs_s, s.cwiseAbs().maxCoeff());
    const double g_x = 2.0 * delta.x();
    const double g_y = 2.0 * delta.y();
    task.J_pG[i] << k * c, k * sn, k * sn, -k * c, k * (g_x * c + g_y * sn),
        k * (g_x * sn - g_y * c);
  }
  const double gamma = sum_delta2 * inv_n;
  task.gamma = gamma;
  task.max_abs_s = max_abs_s;
  finish_error(sigma_star, gamma_star, task);

  Eigen::Matrix3d rz;
  rz << c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0;
  const double sx = task.sigma.x();
  const double sy = task.sigma.y();
  Eigen::Matrix3d j0;
  j0 << -1.0, 0.0, -sx, 0.0, 1.0, -sy, 0.0, 0.0, -2.0 * gamma;
  task.J_pA.noalias() = (j0 / h) * rz.transpose();
  task.J_omega << m_xy * inv_n, 1.0 + m_xx * inv_n, -sy, 1.0 + m_yy * inv_n, m_xy * inv_n, sx,
      2.0 * inv_n * sum_yq, 2.0 * inv_n * sum_xq, 0.0;

  // Section 4.1/5: rho_i = 1/h, so Var_rho(s) = gamma and det J_pA = 2 gamma / h^3.
  task.var_rho = gamma;
  task.det_J_pA = 2.0 * gamma / (h * h * h);
  if (!(gamma >= guards.var_rho_min)) {
    return Status::kDegenerate;
  }
  const double inv_2g = 1.0 / (2.0 * gamma);
  Eigen::Matrix3d j0_inv;
  j0_inv << -1.0, 0.0, sx * inv_2g, 0.0, 1.0, -sy * inv_2g, 0.0, 0.0, -inv_2g;
  task.J_pA_inv.noalias() = rz * (h * j0_inv);
  return Status::kOk;
}

Status compute_primary_task(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                            const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                            double gamma_star, const Guards& guards, bool allow_fast_path,
                            PrimaryTask& task) {
  if (allow_fast_path && hover_fast_path_applies(r_world_m, R_A, camera)) {
    return compute_primary_task_hover(r_world_m, R_A, camera, sigma_star, gamma_star, guards, task);
  }
  return compute_primary_task_general(r_world_m, R_A, camera, sigma_star, gamma_star, guards, task);
}

Eigen::Vector3d apply_J_pG(const PrimaryTask& task, const Vector2dList& u) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < task.J_pG.size(); ++i) {
    sum.noalias() += task.J_pG[i] * u[i];
  }
  return sum;
}

}  // namespace coop::control
