/// @file
/// Common vocabulary of coop_control: step status, scheme choice, guard thresholds
/// (control.md sections 6 and 12). Identifiers that name a control.md symbol keep its spelling
/// (R_A, J_pA, v_A, ...), in the style of Drake's monogram notation.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace coop::control {

/// Outcome of a control step (control.md section 12). Anything but kOk comes with the safe
/// command: v_A = 0 (hover) and every v_Gi = 0 (stop).
enum class Status : std::uint8_t {
  kOk = 0,
  kBadInput,      ///< non-finite input, R_A not a rotation, inconsistent sizes, bad broadcast w_G
  kBadMission,    ///< a per-cycle mission failed validation (the parameter is named)
  kTooFewUgvs,    ///< N < 2: gamma == 0 and J_pA is singular (section 5)
  kBehindCamera,  ///< some Z_i <= Guards::z_min_m
  kDegenerate,    ///< Var_rho(s) < Guards::var_rho_min (UGVs coincident) or a non-finite result
};

/// Stable lower-case name of a status ("ok", "bad_input", ...), for logs and messages.
const char* to_string(Status status);

/// Generalized inverse used for the primary task (control.md section 6).
enum class Scheme : std::uint8_t {
  kScheme1,          ///< G = [J_pA^-1; 0]: the UAV alone does the primary task (eq. 3)
  kScheme2,          ///< weighted pseudoinverse with the mission's fixed W (eq. 4)
  kScheme2Adaptive,  ///< eq. 4 with w_A = 1, w_G = 1 + k_oa max_i ||v_oa,i|| (section 6.3)
};

/// Stable lower-case name of a scheme ("scheme1", "scheme2", "scheme2_adaptive").
const char* to_string(Scheme scheme);

/// Thresholds of the guard table (control.md section 12).
struct Guards {
  double z_min_m = 0.05;             ///< a point with depth Z_i <= z_min_m is "behind the camera"
  double var_rho_min = 1e-6;         ///< Var_rho(s) below this: UGVs coincident, J_pA ~ singular
  double rotation_tolerance = 1e-6;  ///< R_A is refused when ||R_A^T R_A - I||_F exceeds this
};

/// One 2-D vector per UGV (image points, horizontal velocities, offsets).
using Vector2dList = std::vector<Eigen::Vector2d>;
/// One 3-D vector per UGV (relative positions r_i).
using Vector3dList = std::vector<Eigen::Vector3d>;

}  // namespace coop::control
