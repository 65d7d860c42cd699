/// @file
/// `coopctl report`: reads a run's MCAP recording, extracts the task's time series and the
/// ground truth, computes the key figures (run_summary.proto) and renders PNG plots with
/// gnuplot. Works on an unfinished recording (a killed run): its truncated tail is skipped.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "run_summary.pb.h"

namespace coop::coopctl {

struct TaskSample {
  double t = 0.0;
  std::array<double, 3> e_p{};
  double e_p_norm = 0.0;
  double e_s_norm = 0.0;
  double w_g = 0.0;
  double v_a_norm = 0.0;
  std::uint32_t active = 0;
  std::uint32_t flags = 0;
  std::map<std::uint32_t, double> ugv_speed;  ///< |v_G,i + v_oa,i| (applied velocity)
};

struct TruthSample {
  double t = 0.0;
  std::array<double, 3> uav{};
  std::array<double, 4> attitude{1, 0, 0, 0};  ///< w, x, y, z
  std::map<std::uint32_t, std::array<double, 2>> ugvs;
  bool contact = false;
};

struct RunSeries {
  std::string scenario;
  std::uint64_t seed = 0;  ///< the scenario's seed, from the recording's metadata
  std::vector<TaskSample> task;
  std::vector<std::pair<double, double>> max_v_oa;  ///< t, max_i |v_oa,i| (weighting gain)
  std::vector<TruthSample> truth;
  std::vector<std::array<double, 3>> obstacles;  ///< x, y, radius
  double tan_half_fov_x = 1.0;                   ///< from the camera intrinsics
  double tan_half_fov_y = 0.75;
  double ugv_radius_m = 0.065;
  std::uint64_t records = 0;
  bool truncated = false;
  std::vector<std::string> warnings;
};

/// Reads the recording. Throws std::runtime_error if the file is not MCAP at all.
RunSeries load_run(const std::string& mcap_path);

/// The key figures of a run (intervals of obstacle avoidance, errors in and after them, ...).
summary::RunSummary summarize(const RunSeries& run);

/// Writes summary.json, the data files, plot.gp and the PNGs (when gnuplot is installed) into
/// `out_dir`. Returns the list of files written.
std::vector<std::string> write_report(const RunSeries& run, const summary::RunSummary& summary,
                                      const std::string& out_dir);

}  // namespace coop::coopctl
