/// @file
/// Runs a scenario through a Localizer and scores the estimates against the ground truth.
#pragma once

#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "localizer.hpp"
#include "scenario.hpp"

namespace coop::localizer::test {

struct Record {
  std::optional<Estimates> estimates;
  FrameTruth truth;
};

/// Every frame of a run, and the localizer's counters at the end.
struct RunLog {
  std::vector<Record> frames;
  Counters counters;
  Eigen::Matrix3d R_BC = Eigen::Matrix3d::Identity();
};

inline LocalizerConfig config_for(const ScenarioConfig& scenario) {
  LocalizerConfig c;
  c.ugv_ids = scenario.ids;
  c.R_BC = scenario.R_BC;
  c.t_BC_m = scenario.t_BC_m;
  return c;
}

inline RunLog run_scenario(const ScenarioConfig& scenario, const LocalizerConfig& config) {
  Localizer localizer(config);
  Scenario sim(scenario);
  RunLog run;
  sim.run(localizer, [&](const std::optional<Estimates>& e, const FrameTruth& truth) {
    run.frames.push_back({e, truth});
  });
  run.counters = localizer.counters();
  run.R_BC = scenario.R_BC;
  return run;
}

inline RunLog run_scenario(const ScenarioConfig& scenario) {
  return run_scenario(scenario, config_for(scenario));
}

inline bool confirmed(TrackStatus s) {
  return s == TrackStatus::kTracking || s == TrackStatus::kCoasting;
}

/// Index of the true UGV nearest to an estimated camera-frame position.
inline std::size_t nearest_truth(const FrameTruth& truth, const Eigen::Vector3d& p) {
  std::size_t best = 0;
  for (std::size_t j = 1; j < truth.position_c_m.size(); ++j) {
    if ((truth.position_c_m[j] - p).norm() < (truth.position_c_m[best] - p).norm()) {
      best = j;
    }
  }
  return best;
}

/// UGV i is correctly identified in a frame: its estimate is confirmed (TRACKING or COASTING)
/// and the true UGV nearest to it is i.
inline bool identified(const Record& r, std::size_t i) {
  if (!r.estimates) {
    return false;
  }
  const UgvEstimate& e = r.estimates->ugvs[i];
  return confirmed(e.status) && nearest_truth(r.truth, e.position_c_m) == i;
}

struct Scores {
  int frames = 0;          ///< frames scored (after the start-up time)
  int frames_correct = 0;  ///< every UGV in view correctly identified
  int in_view = 0;         ///< (frame, UGV in view) pairs
  int in_view_correct = 0;
  int wrong_identity = 0;  ///< confirmed estimates nearest to another UGV
  int far_claims = 0;      ///< confirmed estimates more than 0.3 m from their UGV
  int ghost_claims = 0;    ///< non-LOST estimates more than 0.3 m from every UGV
  double rmse_m = 0.0;     ///< TRACKING estimates, 3-D, camera frame
  double rmse_xy_m = 0.0;  ///< horizontal part (W)
  double max_error_m = 0.0;
  int tracking_samples = 0;
  double mean_nees = 0.0;  ///< 3-D NEES of TRACKING estimates (3 if consistent)
  double heading_rmse_rad = 0.0;
  int heading_samples = 0;
  double ratio() const { return frames > 0 ? static_cast<double>(frames_correct) / frames : 0.0; }
};

inline Scores score(const RunLog& run, double from_s, double to_s = 1e9) {
  Scores s;
  double se = 0.0;
  double se_xy = 0.0;
  double nees = 0.0;
  double she = 0.0;
  for (const Record& r : run.frames) {
    if (!r.estimates || r.truth.time_s < from_s || r.truth.time_s > to_s) {
      continue;
    }
    const Estimates& est = *r.estimates;
    const FrameTruth& truth = r.truth;
    ++s.frames;
    bool all = true;
    for (std::size_t i = 0; i < est.ugvs.size(); ++i) {
      const UgvEstimate& e = est.ugvs[i];
      if (truth.in_view[i]) {
        ++s.in_view;
        const bool ok = identified(r, i);
        s.in_view_correct += ok ? 1 : 0;
        all = all && ok;
      }
      if (confirmed(e.status) && nearest_truth(truth, e.position_c_m) != i) {
        ++s.wrong_identity;
      }
      const Eigen::Vector3d err = e.position_c_m - truth.position_c_m[i];
      if (confirmed(e.status) && err.norm() > 0.3) {
        ++s.far_claims;
      }
      if (e.status != TrackStatus::kLost &&
          (truth.position_c_m[nearest_truth(truth, e.position_c_m)] - e.position_c_m).norm() >
              0.3) {
        ++s.ghost_claims;
      }
      if (e.status == TrackStatus::kTracking) {
        se += err.squaredNorm();
        const Eigen::Matrix3d R_WC = est.uav_attitude.toRotationMatrix() * run.R_BC;
        se_xy += (R_WC * err).head<2>().squaredNorm();
        s.max_error_m = std::max(s.max_error_m, err.norm());
        nees += err.dot(e.covariance_c_m2.ldlt().solve(err));
        ++s.tracking_samples;
      }
      if (e.heading_valid) {
        const double d = wrap_angle(e.heading_rad - truth.heading_w_rad[i]);
        she += d * d;
        ++s.heading_samples;
      }
    }
    s.frames_correct += all ? 1 : 0;
  }
  if (s.tracking_samples > 0) {
    s.rmse_m = std::sqrt(se / s.tracking_samples);
    s.rmse_xy_m = std::sqrt(se_xy / s.tracking_samples);
    s.mean_nees = nees / s.tracking_samples;
  }
  if (s.heading_samples > 0) {
    s.heading_rmse_rad = std::sqrt(she / s.heading_samples);
  }
  return s;
}

inline void print(const char* name, const Scores& s) {
  std::printf(
      "[%s] frames %d, all-identified %.2f %% (%d/%d), in-view pairs %.2f %%, wrong id %d, "
      "far %d, ghost %d, RMSE %.4f m (xy %.4f, max %.3f, n %d), NEES %.2f, heading RMSE %.2f deg "
      "(n %d)\n",
      name, s.frames, 100.0 * s.ratio(), s.frames_correct, s.frames,
      s.in_view > 0 ? 100.0 * s.in_view_correct / s.in_view : 0.0, s.wrong_identity, s.far_claims,
      s.ghost_claims, s.rmse_m, s.rmse_xy_m, s.max_error_m, s.tracking_samples, s.mean_nees,
      s.heading_rmse_rad * 180.0 / 3.14159265358979323846, s.heading_samples);
}

}  // namespace coop::localizer::test
