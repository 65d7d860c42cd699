// The full control step (control.md section 9): P1 for every scheme, the decomposition, the
// structured step against the dense reference, drift invariance, weights and configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <stdexcept>
#include <string>

#include "coop/control/controller.hpp"
#include "coop/control/dense_reference.hpp"
#include "coop/control/primary_task.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using test::Random;

constexpr Scheme kAllSchemes[] = {Scheme::kScheme1, Scheme::kScheme2, Scheme::kScheme2Adaptive};

ControllerParams params_for(Scheme scheme) {
  ControllerParams params;
  params.camera = test::offset_camera();
  params.mission.scheme = scheme;
  params.mission.sigma_star = Eigen::Vector2d(0.02, -0.01);
  params.mission.k_p_1_s = Eigen::Vector3d(1.0, 0.7, 1.5);
  params.mission.k_s_1_s = 0.8;
  params.mission.v_nav_m_s = Eigen::Vector2d(0.1, -0.05);
  params.mission.w_A = Eigen::Vector3d(1.0, 2.0, 0.5);
  params.mission.w_G = 1.5;
  params.mission.k_oa_s_m = 50.0;
  return params;
}

/// A busy cycle: tilted UAV, camera offset, angular rate, avoidance terms on some UGVs.
StepInput busy_input(Random& random, int n, test::Scene* scene_out = nullptr) {
  test::Scene scene = test::random_scene_with_camera(random, n, true, test::offset_camera());
  StepInput input = test::make_input(scene);
  input.omega_A_body_rad_s = random.uniform3(-0.3, 0.3);
  for (int i = 0; i < n; ++i) {
    input.v_oa_m_s.push_back(i % 3 == 0 ? random.uniform2(-0.2, 0.2) : Eigen::Vector2d::Zero());
  }
  if (scene_out != nullptr) *scene_out = scene;
  return input;
}

StepOutput run(const ControllerConfig& config, const StepInput& input) {
  ControlWorkspace workspace(config);
  StepOutput output(config.params().capacity);
  control_step(config, input, workspace, output);
  return output;
}

TEST(ControlStep, P1ResidualIsRoundOffForEveryScheme) {
  Random random(61);
  for (const Scheme scheme : kAllSchemes) {
    const ControllerConfig config(params_for(scheme));
    for (int trial = 0; trial < 20; ++trial) {
      test::Scene scene;
      const StepInput input = busy_input(random, random.integer(2, 40), &scene);
      const StepOutput out = run(config, input);
      ASSERT_EQ(out.status, Status::kOk) << out.message;
      EXPECT_LT(out.diagnostics.p1_residual, 1e-12) << to_string(scheme);

      // Independent recomputation with the dense Jacobians.
      const DensePrimary dense =
          dense_primary(input.r_world_m, input.R_A, scene.camera, config.mission().sigma_star,
                        config.mission().gamma_star);
      Eigen::VectorXd applied = test::stacked_command(out);
      for (std::size_t i = 0; i < input.v_oa_m_s.size(); ++i) {
        applied.segment<2>(3 + 2 * static_cast<Eigen::Index>(i)) += input.v_oa_m_s[i];
      }
      const Eigen::Vector3d residual = dense.J_p * applied +
                                       dense.J_omega * input.omega_A_body_rad_s -
                                       config.mission().k_p_1_s.cwiseProduct(dense.e_p);
      EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-12) << to_string(scheme);
    }
  }
}

TEST(ControlStep, CommandIsTheSumOfItsParts) {
  Random random(62);
  const ControllerConfig config(params_for(Scheme::kScheme2Adaptive));
  const StepOutput out = run(config, busy_input(random, 9));
  ASSERT_EQ(out.status, Status::kOk);
  EXPECT_EQ(out.v_A_m_s,
            out.v_A_primary_m_s + out.v_A_formation_m_s + out.v_A_oa_m_s + out.v_A_nav_m_s);
  EXPECT_EQ(out.v_A_nav_m_s, Eigen::Vector3d(0.1, -0.05, 0.0));
  EXPECT_FALSE(out.v_A_oa_m_s.isZero(1e-6));
  EXPECT_FALSE(out.v_A_formation_m_s.isZero(1e-6));
  for (const UgvOutput& ugv : out.ugvs) {
    EXPECT_EQ(ugv.v_m_s, ugv.v_primary_m_s + ugv.v_formation_m_s + out.v_nav_m_s);
  }
}

TEST(ControlStep, StructuredEqualsDenseReferenceUpToN200) {
  Random random(63);
  for (const Scheme scheme : kAllSchemes) {
    const ControllerConfig config(params_for(scheme));
    for (const int n : {2, 3, 8, 50, 200}) {
      const StepInput input = busy_input(random, n);
      const StepOutput structured = run(config, input);
      const StepOutput dense = dense_control_step(config, input);
      ASSERT_EQ(structured.status, Status::kOk);
      ASSERT_EQ(dense.status, Status::kOk);
      EXPECT_LT(test::relative_difference(test::stacked_command(structured),
                                          test::stacked_command(dense)),
                1e-9)
          << to_string(scheme) << " N = " << n;
      EXPECT_EQ(structured.diagnostics.damping_active, dense.diagnostics.damping_active);
      EXPECT_NEAR(structured.diagnostics.lambda2_m2, dense.diagnostics.lambda2_m2, 1e-12);
      EXPECT_NEAR(structured.diagnostics.var_rho, dense.diagnostics.var_rho,
                  1e-9 * dense.diagnostics.var_rho);
      EXPECT_NEAR(structured.diagnostics.det_J_pA, dense.diagnostics.det_J_pA,
                  1e-9 * dense.diagnostics.det_J_pA);
      EXPECT_NEAR(structured.diagnostics.w_G, dense.diagnostics.w_G, 1e-12);
    }
  }
}

TEST(ControlStep, NavigationDriftLeavesTaskErrorsUnchangedUnderFiniteMotion) {
  Random random(64);
  const ControllerConfig config(params_for(Scheme::kScheme2));
  test::Scene scene = test::random_scene_with_camera(random, 6, true, test::offset_camera());
  const StepOutput before = run(config, test::make_input(scene));
  for (const double scale : {1.0, 10.0, 100.0}) {
    test::Scene moved = scene;
    const Eigen::Vector2d d = scale * config.mission().v_nav_m_s;
    moved.p_A.head<2>() += d;
    for (Eigen::Vector3d& p : moved.points) p.head<2>() += d;
    const StepOutput after = run(config, test::make_input(moved));
    ASSERT_EQ(after.status, Status::kOk);
    EXPECT_LT((after.diagnostics.e_p - before.diagnostics.e_p).norm(), 1e-12) << scale;
    EXPECT_LT(std::abs(after.diagnostics.e_s_norm_m2 - before.diagnostics.e_s_norm_m2), 1e-12);
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      EXPECT_NEAR(after.ugvs[i].formation_error_m2, before.ugvs[i].formation_error_m2, 1e-12);
    }
  }
}

TEST(ControlStep, NavigationDriftIsInvisibleToThePrimaryTask) {
  Random random(65);
  test::Scene scene = test::random_scene(random, 7, true, true);
  PrimaryTask task;
  ASSERT_EQ(compute_primary_task_general(test::relative_positions(scene), scene.R_A, scene.camera,
                                         Eigen::Vector2d::Zero(), 0.06, Guards{}, task),
            Status::kOk);
  const Eigen::Vector2d v_nav(0.13, -0.4);
  const Vector2dList drift(7, v_nav);
  const Eigen::Vector3d rate =
      task.J_pA * Eigen::Vector3d(v_nav.x(), v_nav.y(), 0.0) + apply_J_pG(task, drift);
  EXPECT_LT(rate.norm(), 1e-14);
}

TEST(ControlStep, NavigationDriftAddsOnlyItself) {
  Random random(66);
  ControllerParams with = params_for(Scheme::kScheme2Adaptive);
  ControllerParams without = with;
  without.mission.v_nav_m_s.setZero();
  const StepInput input = busy_input(random, 8);
  const StepOutput a = run(ControllerConfig(with), input);
  const StepOutput b = run(ControllerConfig(without), input);
  const Eigen::Vector2d v_nav = with.mission.v_nav_m_s;
  EXPECT_LT((a.v_A_m_s - b.v_A_m_s - Eigen::Vector3d(v_nav.x(), v_nav.y(), 0.0)).norm(), 1e-15);
  for (std::size_t i = 0; i < a.ugvs.size(); ++i) {
    EXPECT_LT((a.ugvs[i].v_m_s - b.ugvs[i].v_m_s - v_nav).norm(), 1e-15);
  }
}

TEST(ControlStep, FormationCommandsSumToZero) {
  Random random(67);
  for (const Scheme scheme : kAllSchemes) {
    const StepOutput out = run(ControllerConfig(params_for(scheme)), busy_input(random, 12));
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const UgvOutput& ugv : out.ugvs) sum += ugv.v_formation_m_s;
    EXPECT_LT(sum.norm(), 1e-13);
  }
}

TEST(ControlStep, Scheme1LeavesThePrimaryTaskToTheUav) {
  Random random(68);
  const StepOutput out = run(ControllerConfig(params_for(Scheme::kScheme1)), busy_input(random, 5));
  ASSERT_EQ(out.status, Status::kOk);
  for (const UgvOutput& ugv : out.ugvs) EXPECT_TRUE(ugv.v_primary_m_s.isZero(0.0));
  EXPECT_EQ(out.diagnostics.w_G, 0.0);
}

TEST(ControlStep, Scheme2WithHugeUgvWeightEqualsScheme1) {
  Random random(69);
  ControllerParams heavy = params_for(Scheme::kScheme2);
  heavy.mission.w_A.setOnes();
  heavy.mission.w_G = 1e9;
  const StepInput input = busy_input(random, 10);
  const StepOutput s1 = run(ControllerConfig(params_for(Scheme::kScheme1)), input);
  const StepOutput s2 = run(ControllerConfig(heavy), input);
  EXPECT_LT(test::relative_difference(test::stacked_command(s1), test::stacked_command(s2)), 1e-6);
}

TEST(ControlStep, AdaptiveWeightComesFromTheLargestAvoidanceTerm) {
  Random random(70);
  const ControllerConfig config(params_for(Scheme::kScheme2Adaptive));
  StepInput input = busy_input(random, 6);
  double max_norm = 0.0;
  for (const Eigen::Vector2d& v : input.v_oa_m_s) max_norm = std::max(max_norm, v.norm());
  EXPECT_DOUBLE_EQ(run(config, input).diagnostics.w_G, 1.0 + 50.0 * max_norm);
  EXPECT_EQ(run(config, input).diagnostics.w_A, Eigen::Vector3d::Ones());
  input.w_G_broadcast = 7.5;
  EXPECT_EQ(run(config, input).diagnostics.w_G, 7.5);
}

TEST(ControlStep, AvoidanceCompensationCancelsItsPrimaryEffect) {
  Random random(71);
  const ControllerConfig config(params_for(Scheme::kScheme2));
  StepInput input = busy_input(random, 8);
  const StepOutput with_oa = run(config, input);
  std::fill(input.v_oa_m_s.begin(), input.v_oa_m_s.end(), Eigen::Vector2d::Zero());
  const StepOutput without_oa = run(config, input);
  // Only the UAV reacts; the UGV commands (which exclude v_oa) are unchanged.
  EXPECT_LT((with_oa.v_A_m_s - without_oa.v_A_m_s - with_oa.v_A_oa_m_s).norm(), 1e-14);
  for (std::size_t i = 0; i < with_oa.ugvs.size(); ++i) {
    EXPECT_LT((with_oa.ugvs[i].v_m_s - without_oa.ugvs[i].v_m_s).norm(), 1e-15);
  }
}

TEST(ControlStep, HoverFastPathGivesTheGeneralAnswer) {
  Random random(72);
  ControllerParams fast = params_for(Scheme::kScheme2);
  fast.camera = CameraExtrinsics{};
  ControllerParams slow = fast;
  slow.use_hover_fast_path = false;
  const test::Scene scene = test::random_scene(random, 9, false, false);
  StepInput input = test::make_input(scene);
  const StepOutput a = run(ControllerConfig(fast), input);
  const StepOutput b = run(ControllerConfig(slow), input);
  EXPECT_TRUE(a.diagnostics.hover_fast_path);
  EXPECT_FALSE(b.diagnostics.hover_fast_path);
  EXPECT_LT(test::relative_difference(test::stacked_command(a), test::stacked_command(b)), 1e-13);
}

TEST(ControlStep, IdsAreCopiedOrDefaultToTheIndex) {
  Random random(73);
  const ControllerConfig config(params_for(Scheme::kScheme2));
  StepInput input = busy_input(random, 4);
  input.ugv_ids = {7, 3, 11, 42};
  StepOutput out = run(config, input);
  EXPECT_EQ(out.ugvs[2].id, 11u);
  input.ugv_ids.clear();
  out = run(config, input);
  EXPECT_EQ(out.ugvs[3].id, 3u);
}

TEST(ControlStep, WorkspaceGrowsBeyondCapacityAndSaysSo) {
  Random random(74);
  ControllerParams params = params_for(Scheme::kScheme2);
  params.capacity = 4;
  const ControllerConfig config(params);
  ControlWorkspace workspace(config);
  StepOutput out(4);
  control_step(config, busy_input(random, 6), workspace, out);
  EXPECT_EQ(out.status, Status::kOk);
  EXPECT_TRUE(out.diagnostics.capacity_exceeded);
  EXPECT_EQ(workspace.capacity(), 6u);
  control_step(config, busy_input(random, 6), workspace, out);
  EXPECT_FALSE(out.diagnostics.capacity_exceeded);
}

TEST(ControlStep, FormationOffGivesNoFormationTerms) {
  Random random(75);
  ControllerParams params = params_for(Scheme::kScheme2);
  params.mission.formation_enabled = false;
  const StepOutput out = run(ControllerConfig(params), busy_input(random, 5));
  ASSERT_EQ(out.status, Status::kOk);
  EXPECT_FALSE(out.diagnostics.formation_active);
  EXPECT_TRUE(out.v_A_formation_m_s.isZero(0.0));
  for (const UgvOutput& ugv : out.ugvs) EXPECT_TRUE(ugv.v_formation_m_s.isZero(0.0));
  EXPECT_LT(out.diagnostics.p1_residual, 1e-12);
}

TEST(ControlStep, MultiTaskControllerRunsTheStep) {
  Random random(76);
  MultiTaskController controller(params_for(Scheme::kScheme2Adaptive));
  const StepInput input = busy_input(random, 5);
  const StepOutput& out = controller.step(input);
  const StepOutput reference = run(controller.config(), input);
  EXPECT_EQ(&out, &controller.last_output());
  EXPECT_EQ(test::stacked_command(out), test::stacked_command(reference));
}

struct BadParameter {
  const char* name;
  std::function<void(ControllerParams&)> spoil;
};

class ControlConfigRejects : public ::testing::TestWithParam<BadParameter> {};

TEST_P(ControlConfigRejects, InvalidParameterWithItsName) {
  ControllerParams params;
  GetParam().spoil(params);
  try {
    const ControllerConfig config(params);
    FAIL() << "accepted an invalid " << GetParam().name;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(GetParam().name), std::string::npos) << error.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Parameters, ControlConfigRejects,
    ::testing::Values(
        BadParameter{"mission.k_p_1_s", [](ControllerParams& p) { p.mission.k_p_1_s.y() = -1.0; }},
        BadParameter{"mission.k_p_1_s", [](ControllerParams& p) { p.mission.k_p_1_s.x() = 0.0; }},
        BadParameter{"mission.k_s_1_s", [](ControllerParams& p) { p.mission.k_s_1_s = 0.0; }},
        BadParameter{"mission.w_A", [](ControllerParams& p) { p.mission.w_A.z() = -2.0; }},
        BadParameter{"mission.w_G", [](ControllerParams& p) { p.mission.w_G = 0.0; }},
        BadParameter{"mission.gamma_star", [](ControllerParams& p) { p.mission.gamma_star = 0.0; }},
        BadParameter{"mission.gamma_star",
                     [](ControllerParams& p) { p.mission.gamma_star = std::nan(""); }},
        BadParameter{"mission.formation_radius_m",
                     [](ControllerParams& p) { p.mission.formation_radius_m = -0.1; }},
        BadParameter{"mission.formation_radius_m",
                     [](ControllerParams& p) { p.mission.formation_radius_m = 0.0; }},
        BadParameter{"mission.k_oa_s_m", [](ControllerParams& p) { p.mission.k_oa_s_m = -1.0; }},
        BadParameter{"mission.sigma_star",
                     [](ControllerParams& p) { p.mission.sigma_star.x() = INFINITY; }},
        BadParameter{"mission.v_nav_m_s",
                     [](ControllerParams& p) { p.mission.v_nav_m_s.y() = std::nan(""); }},
        BadParameter{"mission.scheme",
                     [](ControllerParams& p) { p.mission.scheme = static_cast<Scheme>(9); }},
        BadParameter{"guards.z_min_m", [](ControllerParams& p) { p.guards.z_min_m = 0.0; }},
        BadParameter{"guards.var_rho_min",
                     [](ControllerParams& p) { p.guards.var_rho_min = -1.0; }},
        BadParameter{"guards.rotation_tolerance",
                     [](ControllerParams& p) { p.guards.rotation_tolerance = 0.0; }},
        BadParameter{"camera.R_BC", [](ControllerParams& p) { p.camera.R_BC *= 1.1; }},
        BadParameter{
            "camera.R_BC",
            [](ControllerParams& p) { p.camera.R_BC = Eigen::Matrix3d::Identity() * -1.0; }},
        BadParameter{"camera.t_BC_m", [](ControllerParams& p) { p.camera.t_BC_m.x() = INFINITY; }},
        BadParameter{"damping_epsilon_fraction",
                     [](ControllerParams& p) { p.damping_epsilon_fraction = 0.0; }},
        BadParameter{"damping_lambda_max_fraction",
                     [](ControllerParams& p) { p.damping_lambda_max_fraction = -0.1; }},
        BadParameter{"capacity", [](ControllerParams& p) { p.capacity = std::size_t{1} << 30; }}),
    [](const ::testing::TestParamInfo<BadParameter>& info) {
      std::string name = info.param.name;
      std::replace(name.begin(), name.end(), '.', '_');
      return name + "_" + std::to_string(info.index);
    });

TEST(ControlConfig, AcceptsDefaultsAndFormationOffWithZeroRadius) {
  EXPECT_NO_THROW(ControllerConfig{ControllerParams{}});
  ControllerParams params;
  params.mission.formation_enabled = false;
  params.mission.formation_radius_m = 0.0;
  EXPECT_NO_THROW(ControllerConfig{params});
}

}  // namespace
}  // namespace coop::control
