// The localizer on the simulator's data: the shipped noisy scenario paper_gazebo (its sensors,
// noise, wind and seed) run by the simulator model library (coop_sim_model, 1 kHz physics), the
// UAV flown by the real autopilot (coop_uav_core) and each UGV driven by the real on-board driver
// (coop_ugv_core), whose wheel odometry is what the localizer receives, exactly as the coop_ugv
// agent publishes it. Only the task controller is replaced: the UGVs follow scripted paths (one
// of them a close pass of two UGVs) and the UAV follows the team's common motion. The estimates
// are scored against the simulator's ground truth. No DDS: the samples are handed over in the
// order and at the tick granularity of a lockstep run (sim/README.md, agents/localizer/README.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "autopilot.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/world.hpp"
#include "driver.hpp"
#include "metrics.hpp"
#include "scenario_world.hpp"

namespace coop::localizer::test {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStartup = 2.0;
constexpr int kStepsPerTick = 10;  // coop_sim's default: 100 Hz ticks at 1 kHz physics

// --- the script ------------------------------------------------------------------------------

/// 3 s^2 - 2 s^3, s clamped to [0, 1].
double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

/// Reference paths of the feature points (W) around the scenario's start placements (4 UGVs, in
/// the scenario's order: ids 1 to 4): a common slow sway of the team along x (the UAV follows
/// it), individual wobbles of different frequencies (so that the motions differ), and UGVs 1 and
/// 3 swapping sides between 14 and 24 s, passing each other at kPassTime with their feature
/// points kPassDistance apart.
class Script {
 public:
  static constexpr double kPassStart = 14.0;
  static constexpr double kPassDuration = 10.0;
  static constexpr double kPassTime = kPassStart + 0.5 * kPassDuration;
  static constexpr double kPassDistance = 0.15;
  static constexpr double kDuration = 45.0;

  explicit Script(std::vector<Eigen::Vector2d> start) : start_(std::move(start)) {}

  /// Team sway: c(t) = A sin(w t) along x.
  Eigen::Vector2d common(double t) const { return {kSwayM * std::sin(kSwayRad * t), 0.0}; }
  Eigen::Vector2d common_rate(double t) const {
    return {kSwayM * kSwayRad * std::cos(kSwayRad * t), 0.0};
  }

  Eigen::Vector2d position(std::size_t i, double t) const {
    return start_[i] + common(t) + wobble(i, t) + pass(i, t);
  }
  Eigen::Vector2d velocity(std::size_t i, double t) const {
    constexpr double h = 1e-4;
    return (position(i, t + h) - position(i, t - h)) / (2.0 * h);
  }

 private:
  static constexpr double kSwayM = 0.5;
  static constexpr double kSwayRad = 2.0 * kPi / 40.0;

  /// Individual motion: an ellipse traced at its own rate, faded in over the first 2 s and,
  /// for the passing pair, faded out around the pass.
  Eigen::Vector2d wobble(std::size_t i, double t) const {
    static const double kAmplitude[4][2] = {{0.12, 0.10}, {0.20, 0.12}, {0.10, 0.14}, {0.18, 0.10}};
    static const double kRate[4] = {0.55, 0.40, 0.70, 0.33};  // rad/s
    const double* a = kAmplitude[i % 4];
    const double w = kRate[i % 4];
    const double phase = 0.9 * static_cast<double>(i);
    double fade = smoothstep(t / 2.0);
    if (passing(i)) {
      fade *= 1.0 - smoothstep((t - (kPassStart - 3.0)) / 2.0) +
              smoothstep((t - (kPassStart + kPassDuration + 1.0)) / 2.0);
    }
    return fade * Eigen::Vector2d(a[0] * (std::cos(w * t + phase) - std::cos(phase)),
                                  a[1] * std::sin(w * t + phase));
  }

  /// UGV 1 (index 0) moves -x, UGV 3 (index 2) +x, converging in y so that their feature points
  /// are kPassDistance apart when side by side.
  Eigen::Vector2d pass(std::size_t i, double t) const {
    if (!passing(i)) {
      return Eigen::Vector2d::Zero();
    }
    const Eigen::Vector2d gap = start_[0] - start_[2];  // (1.1, 0.2) in paper_gazebo
    const double s = smoothstep((t - kPassStart) / kPassDuration);
    // At s = 1/2 the x positions meet and the y gap is kPassDistance; at s = 1 they have swapped.
    const double dy = (std::abs(gap.y()) - kPassDistance) * (gap.y() > 0.0 ? 1.0 : -1.0);
    const Eigen::Vector2d move(-gap.x(), -dy);
    return i == 0 ? Eigen::Vector2d(s * move) : Eigen::Vector2d(-s * move);
  }

  static bool passing(std::size_t i) { return i == 0 || i == 2; }

  std::vector<Eigen::Vector2d> start_;
};

// --- the run ---------------------------------------------------------------------------------

struct TeamRun {
  RunLog log;
  double closest_pass_m = 1e9;  ///< closest feature-point distance of the passing pair
  double closest_pass_time_s = 0.0;
  double max_path_error_m = 0.0;  ///< scripted vs true feature point (the script is followed)
  double max_uav_tilt_rad = 0.0;
  double uav_travel_m = 0.0;
  std::uint64_t contacts = 0;
  double all_identified_s = -1.0;  ///< first frame with every UGV identified (-1: never)
};

std::string scenario_path() { return std::string(COOP_SCENARIO_DIR) + "/paper_gazebo.txtpb"; }

/// Truth of one camera frame, taken at the step that produced it.
FrameTruth frame_truth(const sim::World& world, const sim::CameraConfig& camera) {
  FrameTruth t;
  t.time_s = world.sim_time_s();
  const sim::QuadrotorState& uav = world.uav_state();
  const Eigen::Matrix3d R_A = uav.attitude.toRotationMatrix();
  const Eigen::Matrix3d R_WC = R_A * camera.R_BC;
  const Eigen::Vector3d p_C = uav.position_m + R_A * camera.t_BC_m;
  for (std::size_t i = 0; i < world.ugv_states().size(); ++i) {
    const Eigen::Vector2d x = world.ugv_feature_m(i);
    const Eigen::Vector3d P(x.x(), x.y(), camera.marker_height_m);
    const Eigen::Vector3d Pc = R_WC.transpose() * (P - p_C);
    const double u = camera.fx_px * Pc.x() / Pc.z() + camera.cx_px;
    const double v = camera.fy_px * Pc.y() / Pc.z() + camera.cy_px;
    t.position_c_m.push_back(Pc);
    t.in_view.push_back(Pc.z() > camera.min_depth_m && u >= 0.0 && u < camera.width_px &&
                        v >= 0.0 && v < camera.height_px);
    t.heading_w_rad.push_back(world.ugv_states()[i].heading_rad);
    t.position_w_m.push_back(x);
  }
  return t;
}

/// Translations, field by field as the agents' IDL translators do (the wire in between is
/// lossless).
AttitudeSample attitude_of(const sim::Imu& m) {
  AttitudeSample s;
  s.time_s = m.sim_time_s;
  s.attitude = m.attitude;
  s.angular_velocity_rad_s = m.angular_velocity_rad_s;
  return s;
}
CameraFrame frame_of(const sim::CameraFeatures& m) {
  CameraFrame f;
  f.time_s = m.sim_time_s;
  f.intrinsics = {m.fx_px,
                  m.fy_px,
                  m.cx_px,
                  m.cy_px,
                  static_cast<double>(m.width_px),
                  static_cast<double>(m.height_px)};
  for (const sim::ImagePoint& p : m.points) {
    f.points_px.emplace_back(p.u_px, p.v_px);
  }
  return f;
}
OdometrySample odometry_of(std::uint32_t id, const ugv::OdometryEstimate& o) {
  OdometrySample s;
  s.robot_id = id;
  s.time_s = o.stamp_s;
  s.x_m = o.feature_m.x();
  s.y_m = o.feature_m.y();
  s.heading_rad = o.heading_rad;
  s.linear_m_s = o.linear_m_s;
  s.angular_rad_s = o.angular_rad_s;
  return s;
}

/// Runs paper_gazebo for Script::kDuration. `with_priors`: the localizer is seeded with the
/// scenario's start placements, as coopctl starts it; otherwise identities come from motion only.
/// `seed` replaces the scenario's (every noise stream and the wind derive from it) when not 0.
TeamRun run_team(bool with_priors, std::uint64_t seed = 0) {
  const scenario::Scenario scenario = scenario::load_scenario_file(scenario_path());
  sim::WorldConfig wc = sim::world_config_from(scenario);
  if (seed != 0) {
    wc.seed = seed;
  }
  // The UGVs' obstacle avoidance is off (policy "none", no laser): the script keeps clear of the
  // obstacle, and the avoidance would push the passing pair apart.
  wc.sensors.laser.enabled = false;
  sim::World world(wc);
  const sim::CameraConfig& camera = wc.sensors.camera;

  uav::Autopilot autopilot{uav::AutopilotConfig{}};
  std::vector<ugv::Driver> drivers;
  std::vector<Eigen::Vector2d> start;
  LocalizerConfig lc;
  for (const sim::UgvConfig& u : wc.ugvs) {
    ugv::DriverConfig dc;
    dc.robot_id = u.id;
    dc.initial_heading_rad = u.heading_rad;
    dc.oa_policy = "none";
    drivers.emplace_back(dc);
    start.push_back(u.position_m);
    lc.ugv_ids.push_back(u.id);
  }
  Localizer localizer(lc);
  if (with_priors) {
    const Eigen::Vector2d uav_start = wc.uav.position_m.head<2>();
    for (const sim::UgvConfig& u : wc.ugvs) {
      EXPECT_TRUE(localizer.seed(u.id, u.position_m - uav_start, 0.1, u.heading_rad));
    }
  }
  const Script script(start);

  TeamRun run;
  run.log.R_BC = lc.R_BC;
  std::vector<std::pair<CameraFrame, FrameTruth>> pending;
  const Eigen::Vector3d uav_start = world.uav_state().position_m;
  const auto steps = static_cast<std::uint64_t>(std::llround(Script::kDuration * wc.physics_hz));
  for (std::uint64_t k = 0; k < steps; ++k) {
    const sim::StepOutput& out = world.step();
    // Sensor samples reach every reader as the simulator publishes them.
    if (out.imu.fresh) {
      const sim::Imu& m = out.imu.sample;
      localizer.on_attitude(attitude_of(m));
      autopilot.set_imu({m.sim_time_s, m.attitude, m.angular_velocity_rad_s});
    }
    if (out.altimeter.fresh) {
      localizer.on_altitude({out.altimeter.sample.sim_time_s, out.altimeter.sample.height_m});
      autopilot.set_altimeter({out.altimeter.sample.sim_time_s, out.altimeter.sample.height_m});
    }
    if (out.velocity.fresh) {
      const sim::VelocitySensor& m = out.velocity.sample;
      localizer.on_velocity({m.sim_time_s, m.velocity_m_s});
      autopilot.set_velocity({m.sim_time_s, m.velocity_m_s});
    }
    for (std::size_t i = 0; i < drivers.size(); ++i) {
      if (out.ugvs[i].encoders.fresh) {
        const sim::WheelEncoders& e = out.ugvs[i].encoders.sample;
        drivers[i].set_encoders({e.sim_time_s, e.robot_id, e.left_angle_rad, e.right_angle_rad,
                                 e.left_rate_rad_s, e.right_rate_rad_s});
      }
    }
    if (out.camera.fresh) {
      pending.emplace_back(frame_of(out.camera.sample), frame_truth(world, camera));
    }
    const double t = world.sim_time_s();
    for (std::size_t i = 0; i < drivers.size(); ++i) {
      run.max_path_error_m =
          std::max(run.max_path_error_m, (world.ugv_feature_m(i) - script.position(i, t)).norm());
    }
    const double pass_gap = (world.ugv_feature_m(0) - world.ugv_feature_m(2)).norm();
    if (pass_gap < run.closest_pass_m) {
      run.closest_pass_m = pass_gap;
      run.closest_pass_time_s = t;
    }
    run.max_uav_tilt_rad = std::max(
        run.max_uav_tilt_rad,
        std::acos(std::clamp(world.uav_state().attitude.toRotationMatrix()(2, 2), -1.0, 1.0)));
    if (world.steps() % kStepsPerTick != 0) {
      continue;
    }
    // A tick: the agents step on what was published up to now; the localizer processes the
    // tick's frames once the UGV agents have published the odometry of the same tick (the
    // lockstep order coopctl sets up); the commands reach the world at the next step.
    for (std::size_t i = 0; i < drivers.size(); ++i) {
      ugv::VelocityCommand c;
      c.stamp_s = t;
      c.robot_id = wc.ugvs[i].id;
      // The scripted path, followed on the true position (the script stands in for the task
      // controller and may use the truth; the localizer never sees it).
      c.velocity_m_s = script.velocity(i, t) + (script.position(i, t) - world.ugv_feature_m(i));
      drivers[i].set_command(c);
      const ugv::DriverOutput& d = drivers[i].step(t);
      world.set_wheel_command(
          {wc.ugvs[i].id, t, d.drive.wheels.left_rad_s, d.drive.wheels.right_rad_s});
      if (d.odometry_new) {
        localizer.on_odometry(odometry_of(wc.ugvs[i].id, drivers[i].odometry()));
      }
    }
    uav::VelocityCommand vc;
    vc.stamp_s = t;
    vc.velocity_m_s << script.common_rate(t), 0.0;
    autopilot.set_command(vc);
    const uav::AutopilotOutput& a = autopilot.step(t);
    if (a.valid) {
      world.set_rotor_command({t, a.rotor_speed_rad_s});
    }
    for (const auto& [frame, truth] : pending) {
      run.log.frames.push_back({localizer.on_camera(frame), truth});
    }
    pending.clear();
  }
  run.log.counters = localizer.counters();
  run.all_identified_s = -1.0;
  for (const Record& r : run.log.frames) {
    bool all = true;
    for (std::size_t i = 0; i < drivers.size(); ++i) {
      all = all && identified(r, i);
    }
    if (all) {
      run.all_identified_s = r.truth.time_s;
      break;
    }
  }
  run.uav_travel_m = (world.uav_state().position_m - uav_start).head<2>().norm();
  run.contacts = world.stats().contacts;
  return run;
}

// --- the tests -------------------------------------------------------------------------------

class PaperGazebo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    with_priors_ = new TeamRun(run_team(true));
    motion_only_ = new TeamRun(run_team(false));
    for (const auto& [name, run] : {std::pair<const char*, const TeamRun*>{
                                        "paper_gazebo, start placements known", with_priors_},
                                    std::pair<const char*, const TeamRun*>{
                                        "paper_gazebo, identity from motion only", motion_only_}}) {
      print(name, score(run->log, kStartup));
      std::printf(
          "[%s] all identified at %.2f s; close pass %.3f m at %.2f s; path error <= %.3f m; UAV "
          "tilt <= %.1f deg, %.2f m from its start at the end; contacts %llu; confirmations "
          "%llu, re-acquisitions %llu, identity drops %llu\n",
          name, run->all_identified_s, run->closest_pass_m, run->closest_pass_time_s,
          run->max_path_error_m, run->max_uav_tilt_rad * 180.0 / kPi, run->uav_travel_m,
          static_cast<unsigned long long>(run->contacts),
          static_cast<unsigned long long>(run->log.counters.identity_confirmations),
          static_cast<unsigned long long>(run->log.counters.reacquisitions),
          static_cast<unsigned long long>(run->log.counters.identity_drops));
    }
  }
  static void TearDownTestSuite() {
    delete with_priors_;
    delete motion_only_;
    with_priors_ = motion_only_ = nullptr;
  }
  static TeamRun* with_priors_;
  static TeamRun* motion_only_;
};
TeamRun* PaperGazebo::with_priors_ = nullptr;
TeamRun* PaperGazebo::motion_only_ = nullptr;

TEST_F(PaperGazebo, TheRunIsTheScriptedOne) {
  for (const TeamRun* run : {with_priors_, motion_only_}) {
    EXPECT_GT(run->log.frames.size(), 1300u);  // 30 Hz for 45 s
    EXPECT_LT(run->max_path_error_m, 0.05);
    EXPECT_NEAR(run->closest_pass_time_s, Script::kPassTime, 0.5);
    EXPECT_LT(run->closest_pass_m, Script::kPassDistance + 0.01);
    EXPECT_EQ(run->contacts, 0u);
    EXPECT_GT(run->max_uav_tilt_rad, 0.005);  // the wind tilts the UAV: the attitude matters
    // Every UGV is in view in nearly every frame, so the identity figure covers the whole team.
    int in_view = 0;
    int pairs = 0;
    for (const Record& r : run->log.frames) {
      for (bool v : r.truth.in_view) {
        in_view += v ? 1 : 0;
        ++pairs;
      }
    }
    std::printf("[scripted run] %zu frames, UGVs in view in %d of %d (frame, UGV) pairs\n",
                run->log.frames.size(), in_view, pairs);
    EXPECT_GT(in_view, 0.99 * pairs);
  }
}

TEST_F(PaperGazebo, IdentitiesAreCorrectInAtLeast99PercentOfFramesAfterTwoSeconds) {
  const Scores s = score(with_priors_->log, kStartup);
  EXPECT_GT(s.frames, 1250);
  EXPECT_GE(s.ratio(), 0.99);
}

TEST_F(PaperGazebo, FromMotionOnlyIdentitiesAreCorrectInAtLeast99PercentOfFramesAfterStartUp) {
  // Without the start placements the UGVs must move before their motion identifies them: the
  // script fades their individual motions in over the first 2 s.
  const Scores s = score(motion_only_->log, 2.0 * kStartup);
  EXPECT_GE(s.ratio(), 0.99);
}

TEST_F(PaperGazebo, NoEstimateEverCarriesAnotherUgvsIdentity) {
  EXPECT_EQ(score(with_priors_->log, 0.0).wrong_identity, 0);
  EXPECT_EQ(score(motion_only_->log, 0.0).wrong_identity, 0);
  EXPECT_EQ(score(with_priors_->log, 0.0).far_claims, 0);
  EXPECT_EQ(score(motion_only_->log, 0.0).far_claims, 0);
}

// Error budget of one frame's back-projection at h = 1.5 m (sim defaults): pixel noise
// 1 px x h / f = 4.7 mm and attitude noise 3.5 mrad x h = 5.3 mm per lateral axis, and the
// height error (altimeter 2 cm, about 1 cm after its filter) 1:1 in depth and x r / h sideways:
// about 1.4 cm 3-D and 1 cm horizontally. The filtered estimate must do at least as well as one
// frame; a wrong association (the UGVs are >= 15 cm apart) would show in the maximum.
TEST_F(PaperGazebo, PositionErrorIsBounded) {
  const Scores s = score(with_priors_->log, kStartup);
  EXPECT_GT(s.tracking_samples, 4800);
  EXPECT_LT(s.rmse_m, 0.015);
  EXPECT_LT(s.rmse_xy_m, 0.010);
  EXPECT_LT(s.max_error_m, 0.06);
  const double nees = s.mean_nees;  // 3 for a consistent 3-D estimate
  EXPECT_GT(nees, 0.75);
  EXPECT_LT(nees, 6.0);
}

TEST_F(PaperGazebo, HeadingIsAccurate) {
  const Scores s = score(with_priors_->log, 5.0);
  EXPECT_GT(s.heading_samples, static_cast<int>(0.9 * 4 * s.frames));
  EXPECT_LT(s.heading_rmse_rad, 3.0 * kPi / 180.0);
}

TEST_F(PaperGazebo, ClosePassKeepsIdentities) {
  for (const TeamRun* run : {with_priors_, motion_only_}) {
    int frames = 0;
    int correct = 0;
    for (const Record& r : run->log.frames) {
      if (std::abs(r.truth.time_s - run->closest_pass_time_s) > 1.5) {
        continue;
      }
      ++frames;
      correct += identified(r, 0) && identified(r, 2) ? 1 : 0;
    }
    std::printf("[close pass] %.3f m: UGVs 1 and 3 identified in %d of %d frames within 1.5 s\n",
                run->closest_pass_m, correct, frames);
    EXPECT_GT(frames, 80);
    EXPECT_EQ(correct, frames);
  }
}

// The same run on other seeds of the scenario's noise and wind.
TEST(PaperGazeboSeeds, IdentitiesAndErrorsHoldOnOtherSeeds) {
  double worst_ratio = 1.0;
  double worst_ratio_motion = 1.0;
  double worst_rmse = 0.0;
  double worst_identified_s = 0.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const TeamRun known = run_team(true, seed);
    const TeamRun motion = run_team(false, seed);
    const Scores s = score(known.log, kStartup);
    const Scores m = score(motion.log, 2.0 * kStartup);
    std::printf(
        "[seed %llu] known placements: %.2f %%, RMSE %.4f m (max %.3f); motion only: all "
        "identified at %.2f s, %.2f %% after 4 s; wrong ids %d + %d\n",
        static_cast<unsigned long long>(seed), 100.0 * s.ratio(), s.rmse_m, s.max_error_m,
        motion.all_identified_s, 100.0 * m.ratio(), score(known.log, 0.0).wrong_identity,
        score(motion.log, 0.0).wrong_identity);
    EXPECT_GE(s.ratio(), 0.99) << "seed " << seed;
    EXPECT_GE(m.ratio(), 0.99) << "seed " << seed;
    EXPECT_LT(s.rmse_m, 0.015) << "seed " << seed;
    EXPECT_LT(s.max_error_m, 0.06) << "seed " << seed;
    EXPECT_EQ(score(known.log, 0.0).wrong_identity, 0) << "seed " << seed;
    EXPECT_EQ(score(motion.log, 0.0).wrong_identity, 0) << "seed " << seed;
    EXPECT_GE(motion.all_identified_s, 0.0) << "seed " << seed;
    worst_ratio = std::min(worst_ratio, s.ratio());
    worst_ratio_motion = std::min(worst_ratio_motion, m.ratio());
    worst_rmse = std::max(worst_rmse, s.rmse_m);
    worst_identified_s = std::max(worst_identified_s, motion.all_identified_s);
  }
  std::printf(
      "[seeds 1-10] worst: %.2f %% of frames (known placements), %.2f %% (motion only, after 4 "
      "s), RMSE %.4f m, all identified from motion by %.2f s\n",
      100.0 * worst_ratio, 100.0 * worst_ratio_motion, worst_rmse, worst_identified_s);
}

}  // namespace
}  // namespace coop::localizer::test
