#include "coop/control/dense_reference.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include "step_guards.hpp"

namespace coop::control {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

Eigen::Matrix<double, 3, 2> lift() {
  Eigen::Matrix<double, 3, 2> e = Eigen::Matrix<double, 3, 2>::Zero();
  e.topRows<2>().setIdentity();
  return e;
}

}  // namespace

DensePrimary dense_primary(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                           const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                           double gamma_star) {
  const Eigen::Index n = static_cast<Eigen::Index>(r_world_m.size());
  const Eigen::Matrix3d R_CW = (R_A * camera.R_BC).transpose();
  const Eigen::Matrix3d t_c_skew = skew(camera.R_BC.transpose() * camera.t_BC_m);
  const Eigen::Matrix<double, 3, 2> e = lift();

  // Stacked image-point rates (3.2): ds/dt = S_v v + S_w omega_A.
  DensePrimary out;
  out.s.resize(2 * n);
  Eigen::MatrixXd s_v = Eigen::MatrixXd::Zero(2 * n, 3 + 2 * n);
  Eigen::MatrixXd s_w = Eigen::MatrixXd::Zero(2 * n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p_c = R_CW * r_world_m[static_cast<std::size_t>(i)];
    const double rho = 1.0 / p_c.z();
    const double x = p_c.x() * rho;
    const double y = p_c.y() * rho;
    out.s.segment<2>(2 * i) << x, y;
    Eigen::Matrix<double, 2, 3> l_v;
    l_v << -rho, 0.0, x * rho, 0.0, -rho, y * rho;
    Eigen::Matrix<double, 2, 3> l_w;
    l_w << x * y, -(1.0 + x * x), y, 1.0 + y * y, -x * y, -x;
    const Eigen::Matrix<double, 2, 3> a = l_v * R_CW;
    s_v.block<2, 3>(2 * i, 0) = a;
    s_v.block<2, 2>(2 * i, 3 + 2 * i) = -a * e;
    s_w.block<2, 3>(2 * i, 0) = (l_w - l_v * t_c_skew) * camera.R_BC.transpose();
  }

  // sigma = T_sigma s, gamma = (1/N) ||s - 1 (x) sigma||^2; d(sigma; gamma)/ds = T.
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    sigma += out.s.segment<2>(2 * i);
  }
  sigma /= static_cast<double>(n);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(3, 2 * n);
  double gamma = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d delta = out.s.segment<2>(2 * i) - sigma;
    gamma += delta.squaredNorm();
    t.block<2, 2>(0, 2 * i) = Eigen::Matrix2d::Identity() / static_cast<double>(n);
    t.block<1, 2>(2, 2 * i) = 2.0 * delta.transpose() / static_cast<double>(n);
  }
  gamma /= static_cast<double>(n);
  out.J_p = t * s_v;
  out.J_omega = t * s_w;
  out.e_p << sigma_star - sigma, gamma_star - gamma;
  return out;
}

Eigen::MatrixXd dense_formation_jacobian(const Vector3dList& r_world_m) {
  const Eigen::Index n = static_cast<Eigen::Index>(r_world_m.size());
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& r : r_world_m) {
    mu += r.head<2>();
  }
  mu /= static_cast<double>(n);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, 2 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.block<1, 2>(i, 2 * i) = (r_world_m[static_cast<std::size_t>(i)].head<2>() - mu).transpose();
  }
  Eigen::MatrixXd pi = Eigen::MatrixXd::Identity(2 * n, 2 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      pi.block<2, 2>(2 * i, 2 * j) -= Eigen::Matrix2d::Identity() / static_cast<double>(n);
    }
  }
  return 2.0 * d * pi;
}

double dense_formation_eta(const Vector3dList& r_world_m) {
  const Eigen::Index n = static_cast<Eigen::Index>(r_world_m.size());
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& r : r_world_m) {
    mu += r.head<2>();
  }
  mu /= static_cast<double>(n);
  Eigen::MatrixXd m(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    m.row(i) = (r_world_m[static_cast<std::size_t>(i)].head<2>() - mu).transpose();
  }
  const Eigen::VectorXd a = m.rowwise().squaredNorm();
  const double min_a = a.minCoeff();
  if (!(min_a > 0.0)) {
    return 0.0;
  }
  const Eigen::Matrix2d c = static_cast<double>(n) * Eigen::Matrix2d::Identity() -
                            m.transpose() * a.cwiseInverse().asDiagonal() * m;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(c);
  return std::max(0.0, 4.0 * min_a * eig.eigenvalues().minCoeff() / static_cast<double>(n));
}

Eigen::VectorXd dense_weighted_pinv_solve(const Eigen::MatrixXd& J, const Eigen::VectorXd& w,
                                          const Eigen::VectorXd& b) {
  const Eigen::VectorXd w_inv_sqrt = w.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd j_scaled = J * w_inv_sqrt.asDiagonal();
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(j_scaled);
  return w_inv_sqrt.cwiseProduct(cod.solve(b));
}

Eigen::VectorXd dense_damped_pinv_solve(const Eigen::MatrixXd& J, double lambda2,
                                        const Eigen::VectorXd& b) {
  if (lambda2 <= 0.0) {
    return Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(J).solve(b);
  }
  const Eigen::Index rows = J.rows();
  const Eigen::Index cols = J.cols();
  Eigen::MatrixXd stacked(rows + cols, cols);
  stacked << J, std::sqrt(lambda2) * Eigen::MatrixXd::Identity(cols, cols);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(rows + cols);
  rhs.head(rows) = b;
  return Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(stacked).solve(rhs);
}

StepOutput dense_control_step(const ControllerConfig& config, const StepInput& input) {
  const std::size_t n = input.r_world_m.size();
  const Eigen::Index ni = static_cast<Eigen::Index>(n);
  StepOutput output(n);
  detail::prepare_output(input, n, output);
  const Mission* mission_in_use = nullptr;
  const detail::InputCheck check = detail::check_step_input(config, input, mission_in_use);
  if (check.status != Status::kOk) {
    output.bad_parameter = check.bad_parameter;
    detail::make_safe(check.status, check.message, check.offending_ugv, output);
    return output;
  }
  const Mission& mission = *mission_in_use;
  const ControllerParams& params = config.params();
  StepDiagnostics& diag = output.diagnostics;

  // Guards that need the projection: depth, then the rho-weighted variance (section 5).
  const Eigen::Matrix3d R_WC = camera_to_world(input.R_A, params.camera);
  Eigen::VectorXd depth(ni);
  for (Eigen::Index i = 0; i < ni; ++i) {
    depth(i) = project_point(input.r_world_m[static_cast<std::size_t>(i)], R_WC).p_camera_m.z();
  }
  Eigen::Index argmin = 0;
  diag.min_depth_m = depth.minCoeff(&argmin);
  if (!(diag.min_depth_m > params.guards.z_min_m)) {
    detail::make_safe(Status::kBehindCamera, "a UGV is behind or at the camera plane",
                      static_cast<int>(argmin), output);
    return output;
  }
  const DensePrimary primary = dense_primary(input.r_world_m, input.R_A, params.camera,
                                             mission.sigma_star, mission.gamma_star);
  const Eigen::VectorXd rho = depth.cwiseInverse();
  const Eigen::VectorXd weight = rho / rho.sum();
  const Eigen::Map<const Eigen::Matrix2Xd> s(primary.s.data(), 2, ni);
  const Eigen::Vector2d s_mean_w = s * weight;
  diag.var_rho =
      ((s.colwise() - s_mean_w).colwise().squaredNorm().transpose().cwiseProduct(weight)).sum();
  diag.e_p = primary.e_p;
  diag.e_p_norm = primary.e_p.norm();
  diag.sigma = mission.sigma_star - primary.e_p.head<2>();
  diag.gamma = mission.gamma_star - primary.e_p.z();
  diag.max_abs_s = primary.s.cwiseAbs().maxCoeff();
  for (std::size_t i = 0; i < n; ++i) {
    output.ugvs[i].s = s.col(static_cast<Eigen::Index>(i));
    output.ugvs[i].depth_m = depth(static_cast<Eigen::Index>(i));
  }
  if (!(diag.var_rho >= params.guards.var_rho_min)) {
    detail::make_safe(Status::kDegenerate, "UGVs coincident in the image", -1, output);
    return output;
  }

  const Eigen::Matrix3d J_pA = primary.J_p.leftCols<3>();
  const Eigen::MatrixXd J_pG = primary.J_p.rightCols(2 * ni);
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> J_pA_cod(J_pA);
  const Eigen::Vector3d b =
      mission.k_p_1_s.cwiseProduct(primary.e_p) - primary.J_omega * input.omega_A_body_rad_s;

  Eigen::VectorXd v_oa = Eigen::VectorXd::Zero(2 * ni);
  for (std::size_t i = 0; i < input.v_oa_m_s.size(); ++i) {
    v_oa.segment<2>(2 * static_cast<Eigen::Index>(i)) = input.v_oa_m_s[i];
  }

  Eigen::VectorXd v_Gs = Eigen::VectorXd::Zero(2 * ni);
  if (mission.formation_enabled) {
    const Eigen::MatrixXd J_phi = dense_formation_jacobian(input.r_world_m);
    const double r2 = mission.formation_radius_m * mission.formation_radius_m;
    Eigen::VectorXd e_s(ni);
    Eigen::Vector2d mu = Eigen::Vector2d::Zero();
    for (const Eigen::Vector3d& r : input.r_world_m) {
      mu += r.head<2>();
    }
    mu /= static_cast<double>(n);
    for (Eigen::Index i = 0; i < ni; ++i) {
      e_s(i) = r2 - (input.r_world_m[static_cast<std::size_t>(i)].head<2>() - mu).squaredNorm();
      output.ugvs[static_cast<std::size_t>(i)].formation_error_m2 = e_s(i);
    }
    const double eps = params.damping_epsilon_fraction * mission.formation_radius_m;
    const double lambda_max = params.damping_lambda_max_fraction * mission.formation_radius_m;
    diag.eta_m2 = dense_formation_eta(input.r_world_m);
    diag.lambda2_m2 =
        diag.eta_m2 < eps * eps ? lambda_max * lambda_max * (1.0 - diag.eta_m2 / (eps * eps)) : 0.0;
    diag.damping_active = diag.lambda2_m2 > 0.0;
    diag.formation_active = true;
    diag.e_s_norm_m2 = e_s.norm();
    v_Gs = dense_damped_pinv_solve(J_phi, diag.lambda2_m2, mission.k_s_1_s * e_s);
  }

  Eigen::VectorXd v_p = Eigen::VectorXd::Zero(3 + 2 * ni);
  if (mission.scheme == Scheme::kScheme1) {
    v_p.head<3>() = J_pA_cod.solve(b);
  } else {
    const bool adaptive = mission.scheme == Scheme::kScheme2Adaptive;
    double max_oa = 0.0;
    for (const Eigen::Vector2d& v : input.v_oa_m_s) {
      max_oa = std::max(max_oa, v.norm());
    }
    diag.w_A = adaptive ? Eigen::Vector3d::Ones() : mission.w_A;
    diag.w_G = !adaptive             ? mission.w_G
               : input.w_G_broadcast ? *input.w_G_broadcast
                                     : 1.0 + mission.k_oa_s_m * max_oa;
    Eigen::VectorXd w(3 + 2 * ni);
    w << diag.w_A, Eigen::VectorXd::Constant(2 * ni, diag.w_G);
    v_p = dense_weighted_pinv_solve(primary.J_p, w, b);
  }

  const Eigen::Vector3d v_A_s = J_pA_cod.solve(-(J_pG * v_Gs));
  const Eigen::Vector3d v_A_oa = J_pA_cod.solve(-(J_pG * v_oa));
  output.v_A_primary_m_s = v_p.head<3>();
  output.v_A_formation_m_s = v_A_s;
  output.v_A_oa_m_s = v_A_oa;
  output.v_A_nav_m_s << mission.v_nav_m_s, 0.0;
  output.v_nav_m_s = mission.v_nav_m_s;
  output.v_A_m_s = v_p.head<3>() + v_A_s + v_A_oa + output.v_A_nav_m_s;
  Eigen::VectorXd v_applied(3 + 2 * ni);
  v_applied.head<3>() = output.v_A_m_s;
  for (Eigen::Index i = 0; i < ni; ++i) {
    UgvOutput& ugv = output.ugvs[static_cast<std::size_t>(i)];
    ugv.v_primary_m_s = v_p.segment<2>(3 + 2 * i);
    ugv.v_formation_m_s = v_Gs.segment<2>(2 * i);
    ugv.v_m_s = ugv.v_primary_m_s + ugv.v_formation_m_s + mission.v_nav_m_s;
    v_applied.segment<2>(3 + 2 * i) = ugv.v_m_s + v_oa.segment<2>(2 * i);
  }
  const Eigen::Vector3d residual = primary.J_p * v_applied +
                                   primary.J_omega * input.omega_A_body_rad_s -
                                   mission.k_p_1_s.cwiseProduct(primary.e_p);
  diag.p1_residual = residual.cwiseAbs().maxCoeff();
  diag.det_J_pA = J_pA.determinant();
  diag.cond_J_pA = J_pA.norm() * J_pA.inverse().norm();
  if (!detail::output_is_finite(output)) {
    detail::make_safe(Status::kDegenerate, "non-finite result", -1, output);
  }
  return output;
}

}  // namespace coop::control
