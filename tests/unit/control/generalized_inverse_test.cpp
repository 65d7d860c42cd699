// Generalized inverses (control.md section 6) and compensation (8.1).
#include <gtest/gtest.h>

#include "coop/control/dense_reference.hpp"
#include "coop/control/generalized_inverse.hpp"
#include "coop/control/primary_task.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using test::Random;

PrimaryTask task_for(const test::Scene& scene) {
  PrimaryTask task;
  EXPECT_EQ(compute_primary_task_general(test::relative_positions(scene), scene.R_A, scene.camera,
                                         Eigen::Vector2d::Zero(), 0.0625, Guards{}, task),
            Status::kOk);
  return task;
}

/// J_p v for v = (v_A; v_G).
Eigen::Vector3d apply_J_p(const PrimaryTask& task, const Eigen::Vector3d& v_A,
                          const Vector2dList& v_G) {
  return task.J_pA * v_A + apply_J_pG(task, v_G);
}

TEST(ControlScheme1, IsARightInverse) {
  Random random(41);
  for (int trial = 0; trial < 20; ++trial) {
    const PrimaryTask task =
        task_for(test::random_scene(random, random.integer(2, 20), true, true));
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d v_A;
      Vector2dList v_G;
      solve_scheme1(task, Eigen::Vector3d::Unit(k), v_A, v_G);
      EXPECT_LT((apply_J_p(task, v_A, v_G) - Eigen::Vector3d::Unit(k)).norm(), 1e-12);
      for (const Eigen::Vector2d& v : v_G) {
        EXPECT_TRUE(v.isZero(0.0));
      }
    }
  }
}

TEST(ControlScheme2, IsARightInverseForAnyPositiveWeights) {
  Random random(42);
  for (int trial = 0; trial < 20; ++trial) {
    const PrimaryTask task =
        task_for(test::random_scene(random, random.integer(2, 20), true, true));
    const Eigen::Vector3d w_A = random.uniform3(0.1, 10.0);
    const double w_G = random.uniform(0.1, 10.0);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d v_A;
      Vector2dList v_G;
      ASSERT_TRUE(solve_scheme2(task, w_A, w_G, Eigen::Vector3d::Unit(k), v_A, v_G));
      EXPECT_LT((apply_J_p(task, v_A, v_G) - Eigen::Vector3d::Unit(k)).norm(), 1e-12);
    }
  }
}

TEST(ControlScheme2, EqualsDenseWeightedPseudoinverseUpToN200) {
  Random random(43);
  for (const int n : {2, 3, 5, 17, 64, 200}) {
    const test::Scene scene = test::random_scene(random, n, true, true);
    const PrimaryTask task = task_for(scene);
    const DensePrimary dense = dense_primary(test::relative_positions(scene), scene.R_A,
                                             scene.camera, Eigen::Vector2d::Zero(), 0.0625);
    const Eigen::Vector3d w_A = random.uniform3(0.5, 2.0);
    const double w_G = random.uniform(0.5, 2.0);
    const Eigen::Vector3d b = random.uniform3(-1.0, 1.0);
    Eigen::Vector3d v_A;
    Vector2dList v_G;
    ASSERT_TRUE(solve_scheme2(task, w_A, w_G, b, v_A, v_G));
    Eigen::VectorXd structured(3 + 2 * n);
    structured.head<3>() = v_A;
    for (int i = 0; i < n; ++i) {
      structured.segment<2>(3 + 2 * i) = v_G[static_cast<std::size_t>(i)];
    }
    Eigen::VectorXd w(3 + 2 * n);
    w << w_A, Eigen::VectorXd::Constant(2 * n, w_G);
    const Eigen::VectorXd reference = dense_weighted_pinv_solve(dense.J_p, w, b);
    EXPECT_LT(test::relative_difference(structured, reference), 1e-9) << "N = " << n;
  }
}

TEST(ControlScheme2, MinimizesTheWeightedNorm) {
  Random random(44);
  const PrimaryTask task = task_for(test::random_scene(random, 6, true, true));
  const Eigen::Vector3d w_A(1.0, 2.0, 0.5);
  const double w_G = 3.0;
  const Eigen::Vector3d b = random.uniform3(-1.0, 1.0);
  Eigen::Vector3d v_A;
  Vector2dList v_G;
  ASSERT_TRUE(solve_scheme2(task, w_A, w_G, b, v_A, v_G));
  const auto cost = [&](const Eigen::Vector3d& a, const Vector2dList& g) {
    double c = a.dot(w_A.cwiseProduct(a));
    for (const Eigen::Vector2d& v : g) c += w_G * v.squaredNorm();
    return c;
  };
  const double optimum = cost(v_A, v_G);
  for (int trial = 0; trial < 20; ++trial) {
    // Null-space direction: z - G1 J_p z with the Scheme-1 right inverse G1.
    Vector2dList z_G;
    for (std::size_t i = 0; i < task.size(); ++i) z_G.push_back(random.uniform2(-1.0, 1.0));
    const Eigen::Vector3d z_A = random.uniform3(-1.0, 1.0);
    const Eigen::Vector3d null_A = z_A - task.J_pA_inv * apply_J_p(task, z_A, z_G);
    Vector2dList other_G = v_G;
    for (std::size_t i = 0; i < task.size(); ++i) other_G[i] += z_G[i];
    const Eigen::Vector3d other_A = v_A + null_A;
    ASSERT_LT((apply_J_p(task, other_A, other_G) - b).norm(), 1e-12);
    EXPECT_GT(cost(other_A, other_G), optimum);
  }
}

TEST(ControlScheme2, LargeUgvWeightTendsToScheme1) {
  Random random(45);
  for (int trial = 0; trial < 10; ++trial) {
    const PrimaryTask task =
        task_for(test::random_scene(random, random.integer(2, 12), true, true));
    const Eigen::Vector3d b = random.uniform3(-1.0, 1.0);
    Eigen::Vector3d v_A1;
    Eigen::Vector3d v_A2;
    Vector2dList v_G1;
    Vector2dList v_G2;
    solve_scheme1(task, b, v_A1, v_G1);
    ASSERT_TRUE(solve_scheme2(task, Eigen::Vector3d::Ones(), 1e9, b, v_A2, v_G2));
    EXPECT_LT((v_A2 - v_A1).norm(), 1e-6 * v_A1.norm());
    for (const Eigen::Vector2d& v : v_G2) {
      EXPECT_LT(v.norm(), 1e-6 * v_A1.norm());
    }
  }
}

TEST(ControlScheme2, HoverEffortSplitMatchesSection62) {
  // Square formation of radius 0.5 m under a level UAV at 2 m: sigma = 0, gamma = 0.0625, N = 4.
  test::Scene scene;
  scene.p_A = Eigen::Vector3d(0.0, 0.0, 2.0);
  scene.points = {{0.5, 0.0, 0.0}, {0.0, 0.5, 0.0}, {-0.5, 0.0, 0.0}, {0.0, -0.5, 0.0}};
  const PrimaryTask task = task_for(scene);
  ASSERT_NEAR(task.gamma, 0.0625, 1e-15);
  Eigen::Vector3d v_A;
  Vector2dList v_G;
  ASSERT_TRUE(
      solve_scheme2(task, Eigen::Vector3d::Ones(), 1.0, Eigen::Vector3d::UnitX(), v_A, v_G));
  EXPECT_NEAR((task.J_pA * v_A).x(), 4.0 / 5.0, 1e-12);
  ASSERT_TRUE(
      solve_scheme2(task, Eigen::Vector3d::Ones(), 1.0, Eigen::Vector3d::UnitZ(), v_A, v_G));
  EXPECT_NEAR((task.J_pA * v_A).z(), 0.25 / 1.25, 1e-12);
}

TEST(ControlScheme2, AdaptiveWeightUsesTheLargestAvoidanceSpeed) {
  const Vector2dList v_oa = {{0.0, 0.0}, {0.03, 0.04}, {-0.01, 0.0}};
  EXPECT_DOUBLE_EQ(adaptive_ugv_weight(200.0, v_oa), 1.0 + 200.0 * 0.05);
  EXPECT_DOUBLE_EQ(adaptive_ugv_weight(200.0, Vector2dList(3, Eigen::Vector2d::Zero())), 1.0);
}

TEST(ControlCompensation, CancelsTheAddedUgvVelocity) {
  Random random(46);
  for (int trial = 0; trial < 20; ++trial) {
    const PrimaryTask task =
        task_for(test::random_scene(random, random.integer(2, 20), true, true));
    Vector2dList u;
    for (std::size_t i = 0; i < task.size(); ++i) u.push_back(random.uniform2(-0.3, 0.3));
    const Eigen::Vector3d v_A = compensation_velocity(task, u);
    EXPECT_LT(apply_J_p(task, v_A, u).norm(), 1e-13);
  }
}

}  // namespace
}  // namespace coop::control
