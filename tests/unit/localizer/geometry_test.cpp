#include "geometry.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace coop::localizer {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d tilted_camera(double roll, double pitch, double yaw) {
  const Eigen::Matrix3d R_WB = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  return R_WB * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
}

TEST(Geometry, WrapAngleStaysInHalfOpenRange) {
  EXPECT_NEAR(wrap_angle(3.0 * kPi), -kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-15);
  EXPECT_NEAR(wrap_angle(7.0), 7.0 - 2.0 * kPi, 1e-12);
}

TEST(Geometry, BackProjectionInvertsProjectionUnderTilt) {
  Intrinsics k;
  ViewGeometry view;
  view.R_WC = tilted_camera(0.08, -0.05, 0.7);
  view.depth_m = 2.7;
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(10.0, 20.0), Eigen::Vector2d(320.0, 240.0),
                                    Eigen::Vector2d(630.0, 470.0)}) {
    const auto g = back_project(px.x(), px.y(), k, view);
    ASSERT_TRUE(g);
    EXPECT_NEAR(g->r_m.z(), -2.7, 1e-12);
    const auto back = project(g->r_m, k, view.R_WC);
    ASSERT_TRUE(back);
    EXPECT_NEAR((*back - px).norm(), 0.0, 1e-9);
  }
}

TEST(Geometry, RayAboveTheHorizonIsRefused) {
  Intrinsics k;
  ViewGeometry view;
  // Camera looking sideways (optical axis horizontal): the top half of the image sees the sky.
  view.R_WC = Eigen::AngleAxisd(-kPi / 2.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  view.depth_m = 3.0;
  EXPECT_FALSE(back_project(320.0, 0.0, k, view));
  EXPECT_TRUE(back_project(320.0, 479.0, k, view));
}

TEST(Geometry, BackProjectionCovarianceMatchesMonteCarlo) {
  Intrinsics k;
  ViewGeometry view;
  view.R_WC = tilted_camera(0.05, 0.03, -0.4);
  view.depth_m = 3.0;
  view.pixel_sigma_px = 1.5;
  view.attitude_sigma_rad = 0.004;
  view.depth_sigma_m = 0.03;
  const double u = 520.0;
  const double v = 90.0;
  const auto nominal = back_project(u, v, k, view);
  ASSERT_TRUE(nominal);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix2d sample_cov = Eigen::Matrix2d::Zero();
  const int trials = 20000;
  for (int i = 0; i < trials; ++i) {
    ViewGeometry noisy = view;
    const Eigen::Vector3d dtheta =
        view.attitude_sigma_rad * Eigen::Vector3d(n(rng), n(rng), n(rng));
    noisy.R_WC =
        Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()).toRotationMatrix() * view.R_WC;
    noisy.depth_m += view.depth_sigma_m * n(rng);
    const auto g =
        back_project(u + view.pixel_sigma_px * n(rng), v + view.pixel_sigma_px * n(rng), k, noisy);
    ASSERT_TRUE(g);
    const Eigen::Vector2d e = g->r_m.head<2>() - nominal->r_m.head<2>();
    sample_cov += e * e.transpose() / trials;
  }
  EXPECT_NEAR(sample_cov(0, 0), nominal->covariance_m2(0, 0), 0.05 * nominal->covariance_m2(0, 0));
  EXPECT_NEAR(sample_cov(1, 1), nominal->covariance_m2(1, 1), 0.05 * nominal->covariance_m2(1, 1));
  EXPECT_NEAR(sample_cov(0, 1), nominal->covariance_m2(0, 1),
              0.05 * std::sqrt(nominal->covariance_m2(0, 0) * nominal->covariance_m2(1, 1)));
}

std::vector<RegistrationSample> curve(double phi, const Eigen::Vector2d& t, double noise,
                                      std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, noise);
  std::vector<RegistrationSample> out;
  for (int k = 0; k < 40; ++k) {
    const double s = 0.05 * k;
    const Eigen::Vector2d o(0.5 * std::cos(s) + 0.2 * s, 0.5 * std::sin(s));
    const Eigen::Vector2d q = rotation_2d(phi) * o + t + Eigen::Vector2d(n(rng), n(rng));
    out.push_back({q, o, 1.0 / (noise * noise)});
  }
  return out;
}

TEST(Geometry, RegistrationRecoversRotationAndTranslation) {
  std::mt19937_64 rng(11);
  const auto samples = curve(2.1, Eigen::Vector2d(0.4, -1.3), 0.005, rng);
  const Registration reg = register_trajectory(samples);
  EXPECT_NEAR(wrap_angle(reg.angle_rad - 2.1), 0.0, 0.03);
  EXPECT_NEAR((reg.translation_m - Eigen::Vector2d(0.4, -1.3)).norm(), 0.0, 0.02);
  EXPECT_EQ(reg.dof, 2 * 40 - 3);
  EXPECT_LT(reg.normalized_cost(), 2.0);
  EXPECT_LT(std::sqrt(reg.angle_variance_rad2), 0.03);
}

TEST(Geometry, RegistrationOfAWrongTrajectoryCostsMuchMore) {
  std::mt19937_64 rng(12);
  auto samples = curve(0.3, Eigen::Vector2d::Zero(), 0.005, rng);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double s = 0.05 * static_cast<double>(k);
    samples[k].o_m = Eigen::Vector2d(0.35 * s, 0.0);  // a straight line at another speed
  }
  EXPECT_GT(register_trajectory(samples).normalized_cost(), 50.0);
}

TEST(Geometry, RegistrationWithAPriorStaysNearThePriorForAStationaryTrack) {
  std::vector<RegistrationSample> samples(
      20, RegistrationSample{Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(0.3, 0.3), 1e4});
  const Registration free = register_trajectory(samples);
  EXPECT_NEAR(free.angle_variance_rad2, kPi * kPi, 1e-9) << "no information without motion";
  const Registration prior = register_trajectory(samples, AnglePrior{-1.0, 0.01});
  EXPECT_NEAR(prior.angle_rad, -1.0, 1e-6);
  EXPECT_NEAR(prior.angle_variance_rad2, 0.01, 1e-6);
  EXPECT_EQ(prior.dof, 2 * 20 - 2);
}

TEST(Geometry, RegistrationPriorPullsTheAngleByItsWeight) {
  std::mt19937_64 rng(13);
  const auto samples = curve(0.5, Eigen::Vector2d::Zero(), 0.01, rng);
  const Registration free = register_trajectory(samples);
  const Registration tight = register_trajectory(samples, AnglePrior{0.8, 1e-8});
  EXPECT_NEAR(tight.angle_rad, 0.8, 1e-4);
  EXPECT_GT(tight.cost, free.cost + 100.0) << "a wrong, confident prior is expensive";
  const Registration loose = register_trajectory(samples, AnglePrior{0.8, 100.0});
  EXPECT_NEAR(loose.angle_rad, free.angle_rad, 1e-3);
}

TEST(Geometry, RegistrationNeedsTwoSamples) {
  EXPECT_THROW(register_trajectory({RegistrationSample{}}), std::invalid_argument);
}

}  // namespace
}  // namespace coop::localizer
