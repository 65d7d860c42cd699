// coopctl compare: figures over each run's own obstacle-avoidance windows, and the table.
#include <gtest/gtest.h>

#include "compare.hpp"

namespace coop::coopctl {
namespace {

RunSeries series(double ep_in_oa) {
  RunSeries r;
  r.scenario = "synthetic";
  for (int i = 0; i <= 100; ++i) {
    TaskSample x;
    x.t = 0.1 * i;
    x.active = i == 0 ? 0 : 4;  // the first sample precedes the first cycle over the team
    const bool oa = x.t >= 3.0 && x.t <= 5.0;
    x.e_p_norm = oa ? ep_in_oa : 0.001;
    x.e_s_norm = oa ? 0.2 : 0.01;
    x.v_a_norm = oa ? 0.3 : 0.1;
    x.w_g = oa ? 5.0 : 1.0;
    r.task.push_back(x);
  }
  TruthSample t;
  t.contact = false;
  r.truth.push_back(t);
  return r;
}

summary::RunSummary summary_with_window() {
  summary::RunSummary s;
  auto* w = s.add_oa_windows();
  w->set_start_s(3.0);
  w->set_end_s(5.0);
  s.set_es_recovery_time_s(2.5);
  s.set_min_obstacle_clearance_m(0.07);
  s.set_peak_w_g(5.0);
  return s;
}

TEST(Compare, FiguresCoverOnlyTheAvoidanceWindows) {
  const RunSeries r = series(0.02);
  const auto f = run_figures("a", r, summary_with_window());
  EXPECT_DOUBLE_EQ(f.ep_max_oa, 0.02);
  EXPECT_NEAR(f.ep_rms_oa, 0.02, 1e-12);
  EXPECT_DOUBLE_EQ(f.es_max_oa, 0.2);
  EXPECT_NEAR(f.uav_speed_mean_oa, 0.3, 1e-12);
  // 21 of the 100 samples after the first cycle are in the window (t = 3.0 ... 5.0).
  EXPECT_NEAR(f.uav_speed_mean, (21 * 0.3 + 79 * 0.1) / 100.0, 1e-12);
  EXPECT_NEAR(f.oa_time_s, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(f.es_recovery_s, 2.5);
  EXPECT_DOUBLE_EQ(f.min_clearance_m, 0.07);
  EXPECT_FALSE(f.contact);
}

TEST(Compare, TableHasOneColumnPerRun) {
  const auto a = run_figures("fixed", series(0.02), summary_with_window());
  auto b = run_figures("adaptive", series(0.01), summary_with_window());
  b.es_recovery_s = -1.0;
  const std::string t = comparison_table({a, b});
  EXPECT_NE(t.find("| figure | fixed | adaptive |"), std::string::npos) << t;
  EXPECT_NE(t.find("| max ‖e_p‖ during OA | 0.02 | 0.01 |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 2.5 | never |"), std::string::npos) << t;
}

}  // namespace
}  // namespace coop::coopctl
