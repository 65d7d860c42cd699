// Formation task (control.md section 7): Jacobian, Gram identity, O(N) Woodbury solve against
// the dense COD pseudoinverse, conditioning indicator and variable damping.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "coop/control/dense_reference.hpp"
#include "coop/control/formation.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using test::Random;

Vector3dList random_formation(Random& random, int n, double spread_m = 1.0) {
  Vector3dList r;
  for (int i = 0; i < n; ++i) {
    r.emplace_back(random.uniform(-spread_m, spread_m), random.uniform(-spread_m, spread_m), -2.0);
  }
  return r;
}

Vector3dList regular_polygon(int n, double radius_m, double phase_rad = 0.3) {
  Vector3dList r;
  for (int i = 0; i < n; ++i) {
    const double angle = phase_rad + 2.0 * test::kPi * i / n;
    r.emplace_back(1.0 + radius_m * std::cos(angle), -0.5 + radius_m * std::sin(angle), -2.0);
  }
  return r;
}

FormationGains gains_for(double radius_m, double k_s = 1.0) {
  return FormationGains{radius_m, k_s, 0.1 * radius_m, 0.1 * radius_m};
}

Eigen::VectorXd stack(const Vector2dList& v) {
  Eigen::VectorXd out(2 * static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i)
    out.segment<2>(2 * static_cast<Eigen::Index>(i)) = v[i];
  return out;
}

Eigen::VectorXd phi(const Vector3dList& r) {
  Eigen::Vector2d mu = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& ri : r) mu += ri.head<2>();
  mu /= static_cast<double>(r.size());
  Eigen::VectorXd out(static_cast<Eigen::Index>(r.size()));
  for (std::size_t i = 0; i < r.size(); ++i) {
    out(static_cast<Eigen::Index>(i)) = (r[i].head<2>() - mu).squaredNorm();
  }
  return out;
}

TEST(ControlFormation, JacobianMatchesFiniteDifferences) {
  Random random(51);
  const Vector3dList r = random_formation(random, 7);
  const Eigen::MatrixXd J = dense_formation_jacobian(r);
  constexpr double kStep = 1e-6;
  for (std::size_t i = 0; i < r.size(); ++i) {
    for (int j = 0; j < 2; ++j) {
      Vector3dList plus = r;
      Vector3dList minus = r;
      plus[i](j) += kStep;
      minus[i](j) -= kStep;
      const Eigen::VectorXd fd = (phi(plus) - phi(minus)) / (2.0 * kStep);
      EXPECT_LT((fd - J.col(2 * static_cast<Eigen::Index>(i) + j)).norm(), 1e-8);
    }
  }
}

TEST(ControlFormation, StructuredProductEqualsDenseJacobian) {
  Random random(52);
  const Vector3dList r = random_formation(random, 9);
  FormationTask task;
  compute_formation(r, gains_for(0.5), task);
  Vector2dList v;
  for (int i = 0; i < 9; ++i) v.push_back(random.uniform2(-1.0, 1.0));
  std::vector<double> product;
  apply_J_phi(task.d_m, v, product);
  const Eigen::VectorXd dense = dense_formation_jacobian(r) * stack(v);
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(product.data(), 9) - dense).norm(), 1e-13);
}

TEST(ControlFormation, GramMatrixIdentity71Holds) {
  Random random(53);
  const Vector3dList r = random_formation(random, 8);
  FormationTask task;
  compute_formation(r, gains_for(0.5), task);
  Eigen::MatrixXd m(8, 2);
  for (int i = 0; i < 8; ++i) m.row(i) = task.d_m[static_cast<std::size_t>(i)].transpose();
  const Eigen::VectorXd a = m.rowwise().squaredNorm();
  const Eigen::MatrixXd J = dense_formation_jacobian(r);
  const Eigen::MatrixXd expected =
      4.0 * (Eigen::MatrixXd(a.asDiagonal()) - m * m.transpose() / 8.0);
  EXPECT_LT((J * J.transpose() - expected).norm(), 1e-13 * expected.norm());
}

TEST(ControlFormation, WoodburySolveEqualsDensePseudoinverseUpToN200) {
  Random random(54);
  for (const int n : {3, 4, 7, 16, 64, 200}) {
    const Vector3dList r = random_formation(random, n, 2.0);
    FormationTask task;
    compute_formation(r, gains_for(0.8, 0.7), task);
    ASSERT_FALSE(task.damping_active) << "N = " << n;
    const Eigen::VectorXd e_s = Eigen::Map<const Eigen::VectorXd>(task.e_s_m2.data(), n);
    const Eigen::VectorXd reference =
        dense_damped_pinv_solve(dense_formation_jacobian(r), 0.0, 0.7 * e_s);
    EXPECT_LT(test::relative_difference(stack(task.v_Gs_m_s), reference), 1e-9) << "N = " << n;
  }
}

TEST(ControlFormation, DampedSolveEqualsDenseDampedLeastSquares) {
  Random random(55);
  for (const int n : {2, 3, 10, 50, 200}) {
    // Nearly collinear: y spread 1e-3 of x spread.
    Vector3dList r;
    for (int i = 0; i < n; ++i) {
      r.emplace_back(random.uniform(-1.0, 1.0), random.uniform(-1e-3, 1e-3), -2.0);
    }
    FormationTask task;
    compute_formation(r, gains_for(0.5), task);
    ASSERT_TRUE(task.damping_active) << "N = " << n;
    const Eigen::VectorXd e_s = Eigen::Map<const Eigen::VectorXd>(task.e_s_m2.data(), n);
    const Eigen::VectorXd reference =
        dense_damped_pinv_solve(dense_formation_jacobian(r), task.lambda2_m2, e_s);
    EXPECT_LT(test::relative_difference(stack(task.v_Gs_m_s), reference), 1e-9) << "N = " << n;
  }
}

TEST(ControlFormation, UndampedSolutionRealizesTheTask) {
  Random random(56);
  const Vector3dList r = random_formation(random, 6);
  FormationTask task;
  compute_formation(r, gains_for(0.5, 1.3), task);
  ASSERT_FALSE(task.damping_active);
  std::vector<double> rate;
  apply_J_phi(task.d_m, task.v_Gs_m_s, rate);
  for (std::size_t i = 0; i < rate.size(); ++i) {
    EXPECT_NEAR(rate[i], 1.3 * task.e_s_m2[i], 1e-12);
  }
}

TEST(ControlFormation, VelocitiesSumToZero) {
  Random random(57);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3dList r = random_formation(random, random.integer(2, 30));
    FormationTask task;
    compute_formation(r, gains_for(0.5), task);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& v : task.v_Gs_m_s) sum += v;
    EXPECT_LT(sum.norm(), 1e-13);
  }
}

TEST(ControlFormation, EtaMatchesDenseAndBoundsTheSmallestSingularValue) {
  Random random(58);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3dList r = random_formation(random, random.integer(3, 15));
    FormationTask task;
    compute_formation(r, gains_for(0.5), task);
    EXPECT_NEAR(task.eta_m2, dense_formation_eta(r), 1e-12);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(dense_formation_jacobian(r));
    const double sigma_min = svd.singularValues()(static_cast<Eigen::Index>(r.size()) - 1);
    const double min_a = *std::min_element(task.a_m2.begin(), task.a_m2.end());
    EXPECT_LE(task.eta_m2, sigma_min * sigma_min * (1.0 + 1e-12));
    EXPECT_LE(sigma_min * sigma_min, 4.0 * min_a * (1.0 + 1e-12));
  }
}

TEST(ControlFormation, RegularPolygonHasEta2R2AndNoDamping) {
  for (const int n : {3, 4, 6, 11}) {
    FormationTask task;
    compute_formation(regular_polygon(n, 0.5), gains_for(0.5), task);
    EXPECT_NEAR(task.eta_m2, 2.0 * 0.25, 1e-12) << "N = " << n;
    EXPECT_FALSE(task.damping_active);
    EXPECT_EQ(task.lambda2_m2, 0.0);
    EXPECT_LT(task.e_s_norm_m2, 1e-12);
  }
}

TEST(ControlFormation, DampingTurnsOnNearCollinearAndStaysBounded) {
  const FormationGains gains = gains_for(0.5);
  for (const double offset : {1e-2, 1e-4, 1e-8, 0.0}) {
    // Four UGVs on a line, one lifted off it by `offset`.
    const Vector3dList r = {
        {-0.6, 0.0, -2.0}, {-0.2, 0.0, -2.0}, {0.3, offset, -2.0}, {0.7, 0.0, -2.0}};
    FormationTask task;
    compute_formation(r, gains, task);
    EXPECT_TRUE(task.damping_active) << "offset " << offset;
    EXPECT_GT(task.lambda2_m2, 0.0);
    EXPECT_LE(task.lambda2_m2, gains.lambda_max_m * gains.lambda_max_m);
    const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(task.e_s_m2.data(), 4);
    EXPECT_LE(stack(task.v_Gs_m_s).norm(), b.norm() / (2.0 * std::sqrt(task.lambda2_m2)));
    EXPECT_TRUE(stack(task.v_Gs_m_s).allFinite());
  }
}

TEST(ControlFormation, TwoUgvsAreRankOneAndDamped) {
  const Vector3dList r = {{0.2, 0.1, -2.0}, {-0.3, 0.4, -2.0}};
  FormationTask task;
  compute_formation(r, gains_for(0.5), task);
  EXPECT_EQ(task.eta_m2, 0.0);
  EXPECT_TRUE(task.damping_active);
  // The damped step still reduces the error: phi moves towards R^2.
  std::vector<double> rate;
  apply_J_phi(task.d_m, task.v_Gs_m_s, rate);
  EXPECT_GT(rate[0] * task.e_s_m2[0], 0.0);
}

TEST(ControlFormation, CommonTranslationAndRotationAreInTheNullSpace) {
  Random random(59);
  const Vector3dList r = random_formation(random, 6);
  FormationTask task;
  compute_formation(r, gains_for(0.5), task);
  const Eigen::Vector2d t(0.3, -0.7);
  Vector2dList translation(6, t);
  Vector2dList rotation;
  for (const Eigen::Vector2d& d : task.d_m) rotation.emplace_back(-d.y(), d.x());
  std::vector<double> rate;
  apply_J_phi(task.d_m, translation, rate);
  for (double value : rate) EXPECT_NEAR(value, 0.0, 1e-15);
  apply_J_phi(task.d_m, rotation, rate);
  for (double value : rate) EXPECT_NEAR(value, 0.0, 1e-15);
}

TEST(ControlFormation, SingleUgvGivesZeroVelocity) {
  FormationTask task;
  compute_formation({{0.3, 0.2, -2.0}}, gains_for(0.5), task);
  ASSERT_EQ(task.v_Gs_m_s.size(), 1u);
  EXPECT_TRUE(task.v_Gs_m_s[0].isZero(0.0));
}

}  // namespace
}  // namespace coop::control
