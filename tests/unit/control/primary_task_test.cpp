// Primary task (control.md sections 2-5): features, every Jacobian against finite differences,
// the hover fast path against the general form, and the structural identities.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "coop/control/generalized_inverse.hpp"
#include "coop/control/primary_task.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using test::Random;
using test::Scene;

constexpr double kStep = 1e-6;  // central differences: truncation ~1e-12, round-off ~1e-10

PrimaryTask general_task(const Scene& scene) {
  PrimaryTask task;
  const Status status =
      compute_primary_task_general(test::relative_positions(scene), scene.R_A, scene.camera,
                                   Eigen::Vector2d(0.01, -0.02), 0.06, Guards{}, task);
  EXPECT_EQ(status, Status::kOk);
  return task;
}

struct ConfigCase {
  bool tilted;
  bool camera_offset;
};

class ControlPrimaryJacobian : public ::testing::TestWithParam<ConfigCase> {};

TEST_P(ControlPrimaryJacobian, JpAMatchesFiniteDifferences) {
  Random random(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 9), GetParam().tilted,
                                           GetParam().camera_offset);
    const PrimaryTask task = general_task(scene);
    for (int j = 0; j < 3; ++j) {
      Scene plus = scene;
      Scene minus = scene;
      plus.p_A(j) += kStep;
      minus.p_A(j) -= kStep;
      const Eigen::Vector3d fd = (test::features(plus) - test::features(minus)) / (2.0 * kStep);
      EXPECT_LT((fd - task.J_pA.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << "column " << j;
    }
  }
}

TEST_P(ControlPrimaryJacobian, JpGMatchesFiniteDifferences) {
  Random random(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 9), GetParam().tilted,
                                           GetParam().camera_offset);
    const PrimaryTask task = general_task(scene);
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      for (int j = 0; j < 2; ++j) {
        Scene plus = scene;
        Scene minus = scene;
        plus.points[i](j) += kStep;
        minus.points[i](j) -= kStep;
        const Eigen::Vector3d fd = (test::features(plus) - test::features(minus)) / (2.0 * kStep);
        EXPECT_LT((fd - task.J_pG[i].col(j)).norm(), 1e-7 * (1.0 + fd.norm()))
            << "UGV " << i << " column " << j;
      }
    }
  }
}

TEST_P(ControlPrimaryJacobian, JomegaMatchesFiniteDifferencesInBodyAxes) {
  Random random(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 9), GetParam().tilted,
                                           GetParam().camera_offset);
    const PrimaryTask task = general_task(scene);
    for (int j = 0; j < 3; ++j) {
      // dR_A/dt = R_A [omega]x with omega in body axes.
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(j);
      Scene plus = scene;
      Scene minus = scene;
      plus.R_A = scene.R_A * Eigen::AngleAxisd(kStep, axis).toRotationMatrix();
      minus.R_A = scene.R_A * Eigen::AngleAxisd(-kStep, axis).toRotationMatrix();
      const Eigen::Vector3d fd = (test::features(plus) - test::features(minus)) / (2.0 * kStep);
      EXPECT_LT((fd - task.J_omega.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << "column " << j;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Poses, ControlPrimaryJacobian,
                         ::testing::Values(ConfigCase{false, false}, ConfigCase{true, false},
                                           ConfigCase{true, true}),
                         [](const ::testing::TestParamInfo<ConfigCase>& info) {
                           return std::string(info.param.tilted ? "Tilted" : "Level") +
                                  (info.param.camera_offset ? "CameraOffset" : "DefaultCamera");
                         });

TEST(ControlPrimaryTask, FeaturesAndErrorMatchTheProjection) {
  Random random(14);
  const Scene scene = test::random_scene(random, 6, true, true);
  const Eigen::Vector2d sigma_star(0.05, -0.1);
  PrimaryTask task;
  ASSERT_EQ(compute_primary_task_general(test::relative_positions(scene), scene.R_A, scene.camera,
                                         sigma_star, 0.07, Guards{}, task),
            Status::kOk);
  const Eigen::Vector3d truth = test::features(scene);
  EXPECT_LT((task.sigma - truth.head<2>()).norm(), 1e-14);
  EXPECT_NEAR(task.gamma, truth.z(), 1e-14);
  EXPECT_LT(
      (task.e_p - Eigen::Vector3d(0.05 - truth.x(), -0.1 - truth.y(), 0.07 - truth.z())).norm(),
      1e-14);
}

TEST(ControlPrimaryTask, Sim1InitialErrorMatchesControlMd) {
  Scene scene;
  scene.p_A = Eigen::Vector3d(0.2, 0.1, 1.5);
  scene.points = {{0.7, 0.4, 0.0}, {0.9, -0.5, 0.0}, {-0.2, -0.3, 0.0}, {0.2, 0.6, 0.0}};
  PrimaryTask task;
  ASSERT_EQ(compute_primary_task_general(test::relative_positions(scene), scene.R_A, scene.camera,
                                         Eigen::Vector2d::Zero(), 0.0625, Guards{}, task),
            Status::kOk);
  EXPECT_NEAR(task.e_p.x(), -0.1333, 5e-5);
  EXPECT_NEAR(task.e_p.y(), -0.0333, 5e-5);
  EXPECT_NEAR(task.e_p.z(), -0.1142, 5e-5);
}

TEST(ControlPrimaryTask, DeterminantEqualsTheorem5AndIsPositive) {
  Random random(15);
  for (int trial = 0; trial < 50; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 12), true, true);
    const PrimaryTask task = general_task(scene);
    const double det = task.J_pA.determinant();
    EXPECT_GT(det, 0.0);
    EXPECT_NEAR(task.det_J_pA, det, 1e-10 * std::abs(det));
  }
}

TEST(ControlPrimaryTask, TranslationIdentity31Holds) {
  Random random(16);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 12), true, true);
    const PrimaryTask task = general_task(scene);
    Matrix32d sum = Matrix32d::Zero();
    for (const Matrix32d& block : task.J_pG) {
      sum += block;
    }
    EXPECT_LT((task.J_pA.leftCols<2>() + sum).norm(), 1e-13 * task.J_pA.norm());
  }
}

TEST(ControlPrimaryTask, StoredInverseInvertsJpA) {
  Random random(17);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 12), true, true);
    const PrimaryTask task = general_task(scene);
    EXPECT_LT((task.J_pA * task.J_pA_inv - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(ControlPrimaryHover, FastPathEqualsGeneralForAnyYaw) {
  Random random(18);
  for (int trial = 0; trial < 50; ++trial) {
    const Scene scene = test::random_scene(random, random.integer(2, 16), false, false);
    const Vector3dList r = test::relative_positions(scene);
    ASSERT_TRUE(hover_fast_path_applies(r, scene.R_A, scene.camera));
    PrimaryTask general;
    PrimaryTask hover;
    const Eigen::Vector2d sigma_star(0.02, 0.03);
    ASSERT_EQ(compute_primary_task_general(r, scene.R_A, scene.camera, sigma_star, 0.05, Guards{},
                                           general),
              Status::kOk);
    ASSERT_EQ(
        compute_primary_task_hover(r, scene.R_A, scene.camera, sigma_star, 0.05, Guards{}, hover),
        Status::kOk);
    EXPECT_TRUE(hover.hover_fast_path);
    const double scale = general.J_pA.norm();
    EXPECT_LT((hover.J_pA - general.J_pA).norm(), 1e-13 * scale);
    EXPECT_LT((hover.J_pA_inv - general.J_pA_inv).norm(), 1e-12 * general.J_pA_inv.norm());
    EXPECT_LT((hover.J_omega - general.J_omega).norm(), 1e-13 * general.J_omega.norm());
    for (std::size_t i = 0; i < r.size(); ++i) {
      EXPECT_LT((hover.J_pG[i] - general.J_pG[i]).norm(), 1e-13 * scale);
      EXPECT_LT((hover.s[i] - general.s[i]).norm(), 1e-14);
    }
    EXPECT_LT((hover.e_p - general.e_p).norm(), 1e-14);
    EXPECT_NEAR(hover.det_J_pA, general.det_J_pA, 1e-11 * general.det_J_pA);
    EXPECT_NEAR(hover.var_rho, general.var_rho, 1e-12 * general.var_rho);
  }
}

TEST(ControlPrimaryHover, FastPathRefusesTiltOffsetAndUnequalDepths) {
  Random random(19);
  const Scene level = test::random_scene(random, 5, false, false);
  EXPECT_TRUE(hover_fast_path_applies(test::relative_positions(level), level.R_A, level.camera));

  Scene tilted = level;
  tilted.R_A = level.R_A * test::rpy(1e-6, 0.0, 0.0);
  EXPECT_FALSE(
      hover_fast_path_applies(test::relative_positions(tilted), tilted.R_A, tilted.camera));

  Scene offset = level;
  offset.camera.t_BC_m = Eigen::Vector3d(0.01, 0.0, 0.0);
  EXPECT_FALSE(
      hover_fast_path_applies(test::relative_positions(offset), offset.R_A, offset.camera));

  Scene raised = level;
  raised.points[2].z() = 0.05;
  EXPECT_FALSE(
      hover_fast_path_applies(test::relative_positions(raised), raised.R_A, raised.camera));

  PrimaryTask task;
  EXPECT_EQ(compute_primary_task_hover(test::relative_positions(tilted), tilted.R_A, tilted.camera,
                                       Eigen::Vector2d::Zero(), 0.06, Guards{}, task),
            Status::kBadInput);
}

TEST(ControlPrimaryHover, UgvBlockGramSumIsDiagonal) {
  Random random(20);
  const Scene scene = test::random_scene(random, 7, false, false);
  PrimaryTask task;
  ASSERT_EQ(compute_primary_task_hover(test::relative_positions(scene), scene.R_A, scene.camera,
                                       Eigen::Vector2d::Zero(), 0.06, Guards{}, task),
            Status::kOk);
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Matrix32d& block : task.J_pG) {
    sum += block * block.transpose();
  }
  const double h = task.depth_m[0];
  const double n = static_cast<double>(task.size());
  const Eigen::Matrix3d expected =
      Eigen::Vector3d(1.0, 1.0, 4.0 * task.gamma).asDiagonal() * (1.0 / (n * h * h));
  EXPECT_LT((sum - expected).norm(), 1e-14 * expected.norm());
}

TEST(ControlPrimaryHover, CompensationMatchesSection41ClosedForm) {
  Random random(21);
  Scene scene = test::random_scene(random, 6, false, false);
  scene.R_A.setIdentity();
  PrimaryTask task;
  ASSERT_EQ(compute_primary_task_hover(test::relative_positions(scene), scene.R_A, scene.camera,
                                       Eigen::Vector2d::Zero(), 0.06, Guards{}, task),
            Status::kOk);
  Vector2dList u;
  Eigen::Vector2d u_mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < task.size(); ++i) {
    u.push_back(random.uniform2(-0.3, 0.3));
    u_mean += u.back();
  }
  const double n = static_cast<double>(task.size());
  u_mean /= n;
  double kappa = 0.0;
  for (std::size_t i = 0; i < task.size(); ++i) {
    const Eigen::Vector2d delta = task.s[i] - task.sigma;
    kappa += delta.x() * u[i].x() - delta.y() * u[i].y();
  }
  kappa /= n * task.gamma;
  const Eigen::Vector3d expected(u_mean.x() - task.sigma.x() * kappa,
                                 u_mean.y() + task.sigma.y() * kappa, kappa);
  EXPECT_LT((compensation_velocity(task, u) - expected).norm(), 1e-13);
}

}  // namespace
}  // namespace coop::control
