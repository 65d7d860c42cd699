// The localizer on the synthetic scenario (scenario.hpp), scored against ground truth. The
// figures are printed so that the README's "measured accuracy" can be checked by a run.
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "metrics.hpp"

namespace coop::localizer::test {
namespace {

constexpr double kStartup = 2.0;
constexpr double kPi = 3.14159265358979323846;

class DefaultScenario : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    run_ = new RunLog(run_scenario(default_scenario(1)));
    print("default scenario, seed 1, after 2 s", score(*run_, kStartup));
  }
  static void TearDownTestSuite() {
    delete run_;
    run_ = nullptr;
  }
  static const RunLog& run() { return *run_; }
  static std::size_t index_of(std::uint32_t id) { return id - 1; }

 private:
  static RunLog* run_;
};
RunLog* DefaultScenario::run_ = nullptr;

TEST_F(DefaultScenario, IdentitiesAreCorrectInAtLeast99PercentOfFramesAfterTwoSeconds) {
  const Scores s = score(run(), kStartup);
  EXPECT_GT(s.frames, 1700);
  EXPECT_GE(s.ratio(), 0.99);
}

TEST_F(DefaultScenario, EveryUgvIsIdentifiedWithinTwoSeconds) {
  for (std::size_t i = 0; i < 4; ++i) {
    double first = -1.0;
    for (const Record& r : run().frames) {
      if (identified(r, i)) {
        first = r.truth.time_s;
        break;
      }
    }
    EXPECT_GE(first, 0.0) << "UGV " << i + 1 << " never identified";
    EXPECT_LE(first, kStartup) << "UGV " << i + 1;
  }
}

TEST_F(DefaultScenario, NoEstimateEverCarriesAnotherUgvsIdentity) {
  EXPECT_EQ(score(run(), 0.0).wrong_identity, 0);
}

TEST_F(DefaultScenario, PositionErrorIsBounded) {
  const Scores s = score(run(), kStartup);
  EXPECT_GT(s.tracking_samples, 6000);
  EXPECT_LT(s.rmse_m, 0.03);
  EXPECT_LT(s.rmse_xy_m, 0.025);
  EXPECT_LT(s.max_error_m, 0.10);
}

TEST_F(DefaultScenario, CovarianceIsConsistentWithTheErrors) {
  const double nees = score(run(), kStartup).mean_nees;  // 3 for a consistent 3-D estimate
  EXPECT_GT(nees, 0.75);
  EXPECT_LT(nees, 6.0);
}

TEST_F(DefaultScenario, HeadingIsValidOnceObservableAndAccurate) {
  const Scores s = score(run(), 5.0);
  EXPECT_LT(s.heading_rmse_rad, 3.0 * kPi / 180.0);
  EXPECT_GT(s.heading_samples, static_cast<int>(0.95 * 4 * s.frames));
}

TEST_F(DefaultScenario, ClosePassKeepsIdentities) {
  const std::size_t a = index_of(1);
  const std::size_t b = index_of(2);
  double closest = 1e9;
  int frames = 0;
  int correct = 0;
  for (const Record& r : run().frames) {
    if (std::abs(r.truth.time_s - kClosePassTime) > 1.5) {
      continue;
    }
    closest = std::min(closest, (r.truth.position_w_m[a] - r.truth.position_w_m[b]).norm());
    ++frames;
    correct += identified(r, a) && identified(r, b) ? 1 : 0;
  }
  std::printf("close pass: closest %.3f m, both identified in %d of %d frames\n", closest, correct,
              frames);
  EXPECT_LT(closest, 0.16);
  EXPECT_GT(closest, 0.10);
  EXPECT_EQ(correct, frames);
}

TEST_F(DefaultScenario, UgvLeavingTheViewCoastsThenIsLostThenReacquired) {
  const std::size_t u = index_of(4);
  double exit_s = -1.0;
  double return_s = -1.0;
  for (const Record& r : run().frames) {
    if (r.truth.time_s > 10.0 && exit_s < 0.0 && !r.truth.in_view[u]) {
      exit_s = r.truth.time_s;
    }
    if (exit_s > 0.0 && return_s < 0.0 && r.truth.in_view[u]) {
      return_s = r.truth.time_s;
    }
  }
  ASSERT_GT(exit_s, 0.0) << "UGV 4 never left the view";
  ASSERT_GT(return_s, exit_s + 2.0) << "UGV 4 never came back";
  double reacquired_s = -1.0;
  for (const Record& r : run().frames) {
    const double t = r.truth.time_s;
    const TrackStatus s = r.estimates->ugvs[u].status;
    if (t > exit_s + 0.1 && t < exit_s + 0.9) {
      EXPECT_EQ(s, TrackStatus::kCoasting) << "t = " << t;
    }
    if (t > exit_s + 1.2 && t < return_s) {
      EXPECT_EQ(s, TrackStatus::kLost) << "t = " << t;
    }
    if (t >= return_s && reacquired_s < 0.0 && identified(r, u)) {
      reacquired_s = t;
    }
    if (reacquired_s > 0.0 && r.truth.in_view[u]) {
      EXPECT_TRUE(identified(r, u)) << "t = " << t;
    }
  }
  std::printf("UGV 4: left the view at %.2f s, back at %.2f s, re-identified at %.2f s\n", exit_s,
              return_s, reacquired_s);
  ASSERT_GT(reacquired_s, 0.0);
  EXPECT_LT(reacquired_s - return_s, 0.5);
}

TEST_F(DefaultScenario, FalsePositivesCreateNoTracks) {
  int false_points = 0;
  for (const Record& r : run().frames) {
    false_points += r.truth.false_positives;
  }
  EXPECT_GT(false_points, 250) << "the scenario must exercise false positives";
  const Scores s = score(run(), 0.0);
  EXPECT_EQ(s.far_claims, 0) << "a confirmed estimate left its UGV";
  EXPECT_EQ(s.ghost_claims, 0) << "an estimate sat on a false positive";
  EXPECT_EQ(run().counters.identity_confirmations, 4u);
  EXPECT_EQ(run().counters.identity_drops, 0u);
}

TEST_F(DefaultScenario, OutputIsOneEstimatePerUgvPerFrame) {
  for (const Record& r : run().frames) {
    ASSERT_TRUE(r.estimates);
    ASSERT_EQ(r.estimates->ugvs.size(), 4u);
    EXPECT_EQ(r.estimates->time_s, r.truth.time_s);
    EXPECT_TRUE(r.estimates->uav_state_fresh);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(r.estimates->ugvs[i].robot_id, i + 1);
    }
  }
}

TEST(Scenario, SameSeedGivesIdenticalEstimates) {
  ScenarioConfig sc = default_scenario(5);
  sc.duration_s = 10.0;
  const RunLog a = run_scenario(sc);
  const RunLog b = run_scenario(sc);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    for (std::size_t i = 0; i < 4; ++i) {
      const UgvEstimate& x = a.frames[k].estimates->ugvs[i];
      const UgvEstimate& y = b.frames[k].estimates->ugvs[i];
      ASSERT_EQ(x.status, y.status);
      ASSERT_EQ(x.position_c_m, y.position_c_m);
      ASSERT_EQ(x.covariance_c_m2, y.covariance_c_m2);
    }
  }
}

TEST(Scenario, OtherSeedsMeetTheIdentityTarget) {
  for (std::uint64_t seed = 2; seed <= 6; ++seed) {
    const RunLog run = run_scenario(default_scenario(seed));
    const Scores s = score(run, kStartup);
    EXPECT_GE(s.ratio(), 0.99) << "seed " << seed;
    EXPECT_EQ(s.wrong_identity, 0) << "seed " << seed;
    EXPECT_LT(s.rmse_m, 0.03) << "seed " << seed;
  }
}

TEST(Scenario, UgvsMovingAlikeAreNeverGivenAGuessedIdentity) {
  ScenarioConfig sc = default_scenario(3);
  sc.duration_s = 20.0;
  sc.ids = {1, 2, 3};
  sc.paths.clear();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d offset(-1.0 + 0.9 * k, 0.3 * k);
    sc.paths.push_back([offset](double t) {
      return Eigen::Vector2d(offset + Eigen::Vector2d(0.3 * std::sin(0.4 * t), 0.2 * t / 20.0));
    });
  }
  const RunLog run = run_scenario(sc);
  EXPECT_EQ(run.counters.identity_confirmations, 0u);
  for (const Record& r : run.frames) {
    for (const UgvEstimate& e : r.estimates->ugvs) {
      EXPECT_TRUE(e.status == TrackStatus::kTentative || e.status == TrackStatus::kLost);
    }
  }
}

TEST(Scenario, UgvWithStaleOdometryIsStillTrackedByTheCamera) {
  ScenarioConfig sc = default_scenario(1);
  sc.duration_s = 30.0;
  sc.odometry_enabled = [](std::uint32_t id, double t) { return id != 3 || t < 15.0; };
  const RunLog run = run_scenario(sc);
  const std::size_t u = 2;
  int frames = 0;
  int tracked = 0;
  for (const Record& r : run.frames) {
    if (r.truth.time_s < 15.6) {
      continue;
    }
    const UgvEstimate& e = r.estimates->ugvs[u];
    EXPECT_FALSE(e.odometry_fresh);
    EXPECT_FALSE(e.heading_valid);
    ++frames;
    tracked += identified(r, u) ? 1 : 0;
  }
  EXPECT_GE(tracked, 0.97 * frames);
  EXPECT_EQ(score(run, 0.0).wrong_identity, 0);
}

TEST(Scenario, ImuOutageCoastsLosesAndRecovers) {
  ScenarioConfig sc = default_scenario(1);
  sc.duration_s = 30.0;
  sc.imu_enabled = [](double t) { return t < 20.0 || t > 22.5; };
  const RunLog run = run_scenario(sc);
  for (const Record& r : run.frames) {
    const double t = r.truth.time_s;
    if (t > 20.6 && t < 22.5) {
      EXPECT_FALSE(r.estimates->uav_state_fresh) << t;
      for (const UgvEstimate& e : r.estimates->ugvs) {
        EXPECT_NE(e.status, TrackStatus::kTracking) << t;
        if (t > 21.6) {
          EXPECT_EQ(e.status, TrackStatus::kLost) << t;
        }
      }
    }
  }
  EXPECT_GE(score(run, 24.0).ratio(), 0.99) << "identities are back 1.5 s after the IMU";
  EXPECT_EQ(score(run, 0.0).wrong_identity, 0);
}

TEST(Scenario, VelocitySensorOutageKeepsIdentities) {
  ScenarioConfig sc = default_scenario(2);
  sc.duration_s = 30.0;
  sc.uav_drift_m = 1.0;
  sc.velocity_enabled = [](double t) { return t < 10.0 || t > 13.0; };
  const RunLog run = run_scenario(sc);
  int stale = 0;
  for (const Record& r : run.frames) {
    stale += r.estimates->velocity_fresh ? 0 : 1;
  }
  EXPECT_GT(stale, 60);
  const Scores s = score(run, kStartup);
  EXPECT_GE(s.ratio(), 0.99);
  EXPECT_EQ(s.wrong_identity, 0);
}

TEST(Scenario, OdometryRestartIsDetectedAndTheIdentityKept) {
  ScenarioConfig sc = default_scenario(1);
  sc.duration_s = 30.0;
  sc.odometry_restart = [](std::uint32_t id, double t) {
    return id == 1 && std::abs(t - 12.0) < 1e-9;
  };
  const RunLog run = run_scenario(sc);
  EXPECT_EQ(run.counters.odometry_resets, 1u);
  const Scores s = score(run, kStartup);
  EXPECT_GE(s.ratio(), 0.99);
  EXPECT_EQ(s.wrong_identity, 0);
  const Record& last = run.frames.back();
  EXPECT_TRUE(last.estimates->ugvs[0].heading_valid) << "phi re-learned in the new frame";
  EXPECT_LT(std::abs(wrap_angle(last.estimates->ugvs[0].heading_rad - last.truth.heading_w_rad[0])),
            0.1);
}

TEST(Scenario, OtherCameraMountingAndOffset) {
  ScenarioConfig sc = default_scenario(4);
  sc.duration_s = 30.0;
  // ROS-style optical frame: x_C = -y_B, y_C = -x_B, z_C = -z_B; camera 10 cm ahead, 5 cm below.
  sc.R_BC << 0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0;
  sc.t_BC_m = Eigen::Vector3d(0.1, 0.0, -0.05);
  const RunLog run = run_scenario(sc);
  const Scores s = score(run, kStartup);
  print("ROS-style mounting", s);
  EXPECT_GE(s.ratio(), 0.99);
  EXPECT_EQ(s.wrong_identity, 0);
  EXPECT_LT(s.rmse_m, 0.03);
}

TEST(Scenario, HarderSensorsStillNeverSwapIdentities) {
  ScenarioConfig sc = default_scenario(1);
  sc.miss_probability = 0.15;
  sc.false_positives_per_frame = 1.0;
  sc.pixel_sigma_px = 2.0;
  sc.odometry_scale_sigma = 0.03;
  sc.odometry_drift_sigma_rad_s = 0.01;
  const RunLog run = run_scenario(sc);
  const Scores s = score(run, kStartup);
  print("15 % misses, 1 false positive per frame, 2 px", s);
  EXPECT_GE(s.ratio(), 0.97);
  EXPECT_EQ(s.wrong_identity, 0);
  EXPECT_EQ(s.far_claims, 0);
  EXPECT_EQ(s.ghost_claims, 0);
}

TEST(Scenario, UgvReturningWithoutAPositionPriorIsReidentifiedByItsMotion) {
  // UGV 4's odometry is silent while it is out of view, so its predicted position is given up
  // and it must be identified again from its motion when it comes back.
  ScenarioConfig sc = default_scenario(1);
  sc.duration_s = 45.0;
  sc.odometry_enabled = [](std::uint32_t id, double t) { return id != 4 || t < 28.0 || t > 31.0; };
  const RunLog run = run_scenario(sc);
  const std::size_t u = 3;
  double return_s = -1.0;
  double reidentified_s = -1.0;
  bool lost_prior = false;
  for (const Record& r : run.frames) {
    const double t = r.truth.time_s;
    const UgvEstimate& e = r.estimates->ugvs[u];
    if (t > 28.0 && !r.truth.in_view[u] && e.status == TrackStatus::kLost &&
        e.covariance_c_m2(0, 0) > 1e5) {
      lost_prior = true;
    }
    if (t > 28.0 && return_s < 0.0 && r.truth.in_view[u]) {
      return_s = t;
    }
    if (return_s > 0.0 && reidentified_s < 0.0 && identified(r, u)) {
      reidentified_s = t;
    }
  }
  std::printf("UGV 4 back at %.2f s, re-identified by motion at %.2f s\n", return_s,
              reidentified_s);
  EXPECT_TRUE(lost_prior) << "the test must exercise re-identification without a prior";
  ASSERT_GT(reidentified_s, 0.0);
  EXPECT_LT(reidentified_s - return_s, 1.5);
  EXPECT_EQ(score(run, 0.0).wrong_identity, 0);
  EXPECT_GE(run.counters.identity_confirmations, 5u);
}

TEST(Scenario, ScalesToTwelveUgvs) {
  ScenarioConfig sc = default_scenario(8);
  sc.duration_s = 20.0;
  sc.uav_height_m = 4.0;
  sc.ids.clear();
  sc.paths.clear();
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector2d centre(-2.0 + 1.3 * (k % 4), -1.2 + 1.2 * (k / 4));
    const double radius = 0.25 + 0.03 * k;
    const double rate = (k % 2 == 0 ? 1.0 : -1.0) * (0.3 + 0.04 * k);
    sc.ids.push_back(static_cast<std::uint32_t>(10 + k));
    sc.paths.push_back([=](double t) {
      return Eigen::Vector2d(
          centre + radius * Eigen::Vector2d(std::cos(rate * t + k), std::sin(rate * t + k)));
    });
  }
  const auto t0 = std::chrono::steady_clock::now();
  const RunLog run = run_scenario(sc);
  const double per_frame_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
      static_cast<double>(run.frames.size());
  const Scores s = score(run, 3.0);
  print("12 UGVs", s);
  std::printf("12 UGVs: %.3f ms per frame including the scenario generator\n", per_frame_ms);
  EXPECT_GE(s.ratio(), 0.97);
  EXPECT_EQ(s.wrong_identity, 0);
}

}  // namespace
}  // namespace coop::localizer::test
