/// @file
/// Dense reference implementation of the control step, for tests and benchmarks only: builds
/// J_p (3 x (3+2N)) and J_phi (N x 2N) as dense matrices and solves with
/// Eigen::CompleteOrthogonalDecomposition. O(N^3) and allocating; never use it in a loop.
#pragma once

#include <Eigen/Core>

#include "coop/control/camera.hpp"
#include "coop/control/controller.hpp"
#include "coop/control/types.hpp"

namespace coop::control {

/// Dense primary-task matrices, built from the stacked image-point rates (control.md 3.2).
struct DensePrimary {
  Eigen::MatrixXd J_p;                                ///< (J_pA J_pG), 3 x (3+2N)
  Eigen::Matrix3d J_omega = Eigen::Matrix3d::Zero();  ///< 3x3, w.r.t. body omega_A
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();      ///< (sigma* - sigma; gamma* - gamma)
  Eigen::VectorXd s;                                  ///< stacked image points, 2N
};

/// Dense J_p, J_omega and e_p. Requires every Z_i > 0.
DensePrimary dense_primary(const Vector3dList& r_world_m, const Eigen::Matrix3d& R_A,
                           const CameraExtrinsics& camera, const Eigen::Vector2d& sigma_star,
                           double gamma_star);

/// Dense J_phi = 2 D Pi (control.md 7.1), N x 2N.
Eigen::MatrixXd dense_formation_jacobian(const Vector3dList& r_world_m);

/// eta of (7.2) from dense matrices (eigen-solver on the 2x2 capacitance).
double dense_formation_eta(const Vector3dList& r_world_m);

/// W^-1 J^T (J W^-1 J^T)^-1 b as W^-1/2 pinv(J W^-1/2) b, W = diag(w), by COD.
Eigen::VectorXd dense_weighted_pinv_solve(const Eigen::MatrixXd& J, const Eigen::VectorXd& w,
                                          const Eigen::VectorXd& b);

/// J^T (J J^T + lambda^2 I)^-1 b as pinv([J; lambda I]) [b; 0], by COD (lambda2 = 0: pinv(J) b).
Eigen::VectorXd dense_damped_pinv_solve(const Eigen::MatrixXd& J, double lambda2,
                                        const Eigen::VectorXd& b);

/// The whole control step with dense matrices; same guards, statuses and output layout as
/// control_step() (cond_J_pA, var_rho and the hover flag excepted: computed densely / false).
StepOutput dense_control_step(const ControllerConfig& config, const StepInput& input);

}  // namespace coop::control
