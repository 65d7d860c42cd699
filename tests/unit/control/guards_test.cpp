// Degenerate and invalid input (control.md section 12): a defined status, the safe command and
// never a non-finite number, for the structured step and the dense reference alike.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "coop/control/controller.hpp"
#include "coop/control/dense_reference.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using test::Random;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool all_finite(const StepOutput& out) {
  bool ok = test::stacked_command(out).allFinite() && out.v_A_primary_m_s.allFinite() &&
            out.v_A_formation_m_s.allFinite() && out.v_A_oa_m_s.allFinite() &&
            out.diagnostics.e_p.allFinite() && out.diagnostics.sigma.allFinite();
  const StepDiagnostics& d = out.diagnostics;
  for (double v : {d.e_p_norm, d.e_s_norm_m2, d.gamma, d.w_G, d.eta_m2, d.lambda2_m2, d.det_J_pA,
                   d.var_rho, d.cond_J_pA, d.min_depth_m, d.max_abs_s, d.p1_residual}) {
    ok = ok && std::isfinite(v);
  }
  for (const UgvOutput& ugv : out.ugvs) {
    ok = ok && ugv.s.allFinite() && std::isfinite(ugv.depth_m) &&
         std::isfinite(ugv.formation_error_m2);
  }
  return ok;
}

class ControlGuards : public ::testing::Test {
 protected:
  ControlGuards() : config_(make_params()), workspace_(config_), output_(64) {}

  static ControllerParams make_params() {
    ControllerParams params;
    params.mission.scheme = Scheme::kScheme2Adaptive;
    params.mission.k_oa_s_m = 10.0;
    params.mission.v_nav_m_s = Eigen::Vector2d(0.1, 0.0);
    return params;
  }

  /// A valid 5-UGV cycle with v_oa, so that every input field is in use.
  StepInput valid_input() {
    Random random(81);
    StepInput input = test::make_input(test::random_scene(random, 5, true, false));
    input.omega_A_body_rad_s = Eigen::Vector3d(0.1, -0.05, 0.2);
    input.v_oa_m_s.assign(5, Eigen::Vector2d(0.01, 0.02));
    return input;
  }

  /// Runs both implementations; checks status, safe command and finiteness on both.
  void expect_rejected(const StepInput& input, Status expected, int offending = -1) {
    control_step(config_, input, workspace_, output_);
    EXPECT_EQ(output_.status, expected) << to_string(output_.status) << ": " << output_.message;
    EXPECT_TRUE(test::is_safe_command(output_));
    EXPECT_TRUE(all_finite(output_));
    EXPECT_EQ(output_.ugvs.size(), input.r_world_m.size());
    EXPECT_STRNE(output_.message, "");
    if (offending >= 0) {
      EXPECT_EQ(output_.offending_ugv, offending);
    }
    const StepOutput dense = dense_control_step(config_, input);
    EXPECT_EQ(dense.status, expected);
    EXPECT_TRUE(test::is_safe_command(dense));
    EXPECT_TRUE(all_finite(dense));
  }

  ControllerConfig config_;
  ControlWorkspace workspace_;
  StepOutput output_;
};

TEST_F(ControlGuards, ValidInputIsAccepted) {
  control_step(config_, valid_input(), workspace_, output_);
  EXPECT_EQ(output_.status, Status::kOk);
  EXPECT_FALSE(test::is_safe_command(output_));
  EXPECT_EQ(dense_control_step(config_, valid_input()).status, Status::kOk);
}

TEST_F(ControlGuards, NoUgvsMeansHover) {
  StepInput input;
  expect_rejected(input, Status::kTooFewUgvs);
}

TEST_F(ControlGuards, OneUgvIsTooFew) {
  StepInput input = valid_input();
  input.r_world_m.resize(1);
  input.ugv_ids.resize(1);
  input.v_oa_m_s.resize(1);
  expect_rejected(input, Status::kTooFewUgvs);
}

TEST_F(ControlGuards, NanInRelativePositionIsBadInput) {
  StepInput input = valid_input();
  input.r_world_m[3].y() = kNan;
  expect_rejected(input, Status::kBadInput, 3);
}

TEST_F(ControlGuards, InfInRelativePositionIsBadInput) {
  StepInput input = valid_input();
  input.r_world_m[1].z() = -kInf;
  expect_rejected(input, Status::kBadInput, 1);
}

TEST_F(ControlGuards, NanInAttitudeIsBadInput) {
  StepInput input = valid_input();
  input.R_A(1, 2) = kNan;
  expect_rejected(input, Status::kBadInput);
}

TEST_F(ControlGuards, NanInAngularRateIsBadInput) {
  StepInput input = valid_input();
  input.omega_A_body_rad_s.x() = kNan;
  expect_rejected(input, Status::kBadInput);
}

TEST_F(ControlGuards, InfInAvoidanceTermIsBadInput) {
  StepInput input = valid_input();
  input.v_oa_m_s[4].x() = kInf;
  expect_rejected(input, Status::kBadInput, 4);
}

TEST_F(ControlGuards, NonFiniteOrNonPositiveBroadcastWeightIsBadInput) {
  for (const double w : {kNan, kInf, 0.0, -3.0}) {
    StepInput input = valid_input();
    input.w_G_broadcast = w;
    expect_rejected(input, Status::kBadInput);
  }
}

TEST_F(ControlGuards, ScaledAttitudeIsNotARotation) {
  StepInput input = valid_input();
  input.R_A *= 1.001;
  expect_rejected(input, Status::kBadInput);
}

TEST_F(ControlGuards, ReflectionIsNotARotation) {
  StepInput input = valid_input();
  input.R_A.col(0) *= -1.0;
  expect_rejected(input, Status::kBadInput);
}

TEST_F(ControlGuards, SlightlyNonOrthogonalAttitudeWithinToleranceIsAccepted) {
  StepInput input = valid_input();
  input.R_A(0, 1) += 1e-9;
  control_step(config_, input, workspace_, output_);
  EXPECT_EQ(output_.status, Status::kOk);
}

TEST_F(ControlGuards, MismatchedSizesAreBadInput) {
  StepInput input = valid_input();
  input.v_oa_m_s.pop_back();
  expect_rejected(input, Status::kBadInput);
  input = valid_input();
  input.ugv_ids.push_back(99);
  expect_rejected(input, Status::kBadInput);
}

TEST_F(ControlGuards, CoincidentUgvsAreDegenerate) {
  StepInput input = valid_input();
  for (Eigen::Vector3d& r : input.r_world_m) r = input.r_world_m.front();
  expect_rejected(input, Status::kDegenerate);
}

TEST_F(ControlGuards, NearlyCoincidentUgvsBelowThresholdAreDegenerate) {
  StepInput input = valid_input();
  for (std::size_t i = 1; i < input.r_world_m.size(); ++i) {
    input.r_world_m[i] = input.r_world_m.front() + Eigen::Vector3d(1e-5 * i, 0.0, 0.0);
  }
  expect_rejected(input, Status::kDegenerate);
}

TEST_F(ControlGuards, UgvAtOrBehindTheCameraPlane) {
  // Level UAV: depth Z = -r_z. 0.04 m is inside z_min = 0.05; 0 is on the plane; 1 is behind.
  for (const double r_z : {-0.04, -0.05, 0.0, 1.0}) {
    StepInput input;
    input.r_world_m = {{0.3, 0.1, -2.0}, {-0.2, 0.4, -2.0}, {0.1, -0.3, r_z}};
    expect_rejected(input, Status::kBehindCamera, 2);
    EXPECT_NEAR(output_.diagnostics.min_depth_m, -r_z, 1e-15);
  }
}

TEST_F(ControlGuards, BadMissionIsRefusedAndNamed) {
  StepInput input = valid_input();
  Mission mission = config_.mission();
  mission.k_p_1_s.z() = -1.0;
  input.mission = &mission;
  expect_rejected(input, Status::kBadMission);
  EXPECT_STREQ(output_.bad_parameter, "mission.k_p_1_s");

  mission = config_.mission();
  mission.gamma_star = kNan;
  expect_rejected(input, Status::kBadMission);
  EXPECT_STREQ(output_.bad_parameter, "mission.gamma_star");

  mission = config_.mission();
  mission.formation_radius_m = 0.0;
  expect_rejected(input, Status::kBadMission);
  EXPECT_STREQ(output_.bad_parameter, "mission.formation_radius_m");
}

TEST_F(ControlGuards, ValidPerCycleMissionIsUsed) {
  StepInput input = valid_input();
  Mission mission = config_.mission();
  mission.v_nav_m_s = Eigen::Vector2d(0.0, 0.3);
  input.mission = &mission;
  control_step(config_, input, workspace_, output_);
  ASSERT_EQ(output_.status, Status::kOk);
  EXPECT_EQ(output_.v_nav_m_s, Eigen::Vector2d(0.0, 0.3));
}

TEST_F(ControlGuards, ControllerRecoversAfterARejectedCycle) {
  StepInput bad = valid_input();
  bad.r_world_m[0].x() = kNan;
  control_step(config_, bad, workspace_, output_);
  ASSERT_EQ(output_.status, Status::kBadInput);
  control_step(config_, valid_input(), workspace_, output_);
  EXPECT_EQ(output_.status, Status::kOk);
  EXPECT_STREQ(output_.message, "");
  EXPECT_EQ(output_.offending_ugv, -1);
  EXPECT_FALSE(test::is_safe_command(output_));
}

TEST_F(ControlGuards, HostileInputNeverProducesNonFiniteOutput) {
  Random random(82);
  const double extremes[] = {kNan, kInf, -kInf, 1e300, -1e300, 1e-300, 0.0, 1e154, 0.05};
  int accepted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    StepInput input = valid_input();
    const int corruptions = random.integer(1, 3);
    for (int c = 0; c < corruptions; ++c) {
      const double value = extremes[random.integer(0, 8)];
      switch (random.integer(0, 4)) {
        case 0:
          input.r_world_m[static_cast<std::size_t>(random.integer(0, 4))](random.integer(0, 2)) =
              value;
          break;
        case 1:
          input.R_A(random.integer(0, 2), random.integer(0, 2)) = value;
          break;
        case 2:
          input.omega_A_body_rad_s(random.integer(0, 2)) = value;
          break;
        case 3:
          input.v_oa_m_s[static_cast<std::size_t>(random.integer(0, 4))](random.integer(0, 1)) =
              value;
          break;
        default:
          input.w_G_broadcast = value;
          break;
      }
    }
    control_step(config_, input, workspace_, output_);
    ASSERT_TRUE(all_finite(output_)) << "trial " << trial;
    if (output_.status == Status::kOk) {
      ++accepted;
    } else {
      ASSERT_TRUE(test::is_safe_command(output_)) << "trial " << trial;
    }
  }
  EXPECT_GT(accepted, 0);
}

}  // namespace
}  // namespace coop::control
