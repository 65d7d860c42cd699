/// @file
/// `coopctl compare RUN_A RUN_B`: the figures that tell two runs of one scenario apart (e.g.
/// Scheme 2 with fixed W = I against adaptive W on the same seed), as a table and one plot.
#pragma once

#include <string>
#include <vector>

#include "report.hpp"

namespace coop::coopctl {

/// One run's comparison figures. "During OA" is the union of that run's obstacle-avoidance
/// windows (summary.oa_windows), so each run is judged over its own avoidance.
struct RunFigures {
  std::string label;
  double ep_max_oa = 0.0;       ///< max ||e_p|| during OA
  double ep_rms_oa = 0.0;       ///< RMS ||e_p|| during OA
  double es_max_oa = 0.0;       ///< max ||e_s|| during OA, m^2
  double es_recovery_s = -1.0;  ///< after the last window, to 1 % of the peak (-1: never)
  double min_clearance_m = 0.0;
  double uav_speed_mean = 0.0;     ///< mean ||v_A|| over the run (UAV effort), m/s
  double uav_speed_mean_oa = 0.0;  ///< mean ||v_A|| during OA, m/s
  double peak_w_g = 0.0;
  double oa_time_s = 0.0;  ///< total time in OA windows
  bool contact = false;
};

RunFigures run_figures(const std::string& label, const RunSeries& run,
                       const summary::RunSummary& summary);

/// The table (GitHub markdown), one row per figure, one column per run.
std::string comparison_table(const std::vector<RunFigures>& runs);

/// Writes compare.md, a_task.dat / b_task.dat, compare.gp and compare.png (with gnuplot) into
/// `out_dir`; returns the files written.
std::vector<std::string> write_comparison(const std::vector<RunFigures>& figures,
                                          const std::vector<const RunSeries*>& runs,
                                          const std::vector<const summary::RunSummary*>& sums,
                                          const std::string& out_dir);

}  // namespace coop::coopctl
