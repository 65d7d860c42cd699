#include "compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace coop::coopctl {

namespace fs = std::filesystem;

namespace {

bool in_oa(const summary::RunSummary& s, double t) {
  for (const auto& w : s.oa_windows()) {
    if (t >= w.start_s() && t <= w.end_s()) {
      return true;
    }
  }
  return false;
}

std::string number(double v, int digits = 3) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
  return buf;
}

}  // namespace

RunFigures run_figures(const std::string& label, const RunSeries& run,
                       const summary::RunSummary& summary) {
  RunFigures f;
  f.label = label;
  double sum_sq = 0.0;
  double speed = 0.0;
  double speed_oa = 0.0;
  std::size_t n = 0;
  std::size_t n_oa = 0;
  for (const TaskSample& x : run.task) {
    if (x.active == 0) {
      continue;  // before the first cycle over the team
    }
    ++n;
    speed += x.v_a_norm;
    if (in_oa(summary, x.t)) {
      ++n_oa;
      f.ep_max_oa = std::max(f.ep_max_oa, x.e_p_norm);
      f.es_max_oa = std::max(f.es_max_oa, x.e_s_norm);
      sum_sq += x.e_p_norm * x.e_p_norm;
      speed_oa += x.v_a_norm;
    }
  }
  f.ep_rms_oa = n_oa > 0 ? std::sqrt(sum_sq / static_cast<double>(n_oa)) : 0.0;
  f.uav_speed_mean = n > 0 ? speed / static_cast<double>(n) : 0.0;
  f.uav_speed_mean_oa = n_oa > 0 ? speed_oa / static_cast<double>(n_oa) : 0.0;
  f.es_recovery_s = summary.es_recovery_time_s();
  f.min_clearance_m = summary.min_obstacle_clearance_m();
  f.peak_w_g = summary.peak_w_g();
  for (const auto& w : summary.oa_windows()) {
    f.oa_time_s += w.end_s() - w.start_s();
  }
  for (const TruthSample& t : run.truth) {
    f.contact = f.contact || t.contact;
  }
  return f;
}

std::string comparison_table(const std::vector<RunFigures>& runs) {
  std::string out = "| figure |";
  std::string rule = "|---|";
  for (const auto& r : runs) {
    out += " " + r.label + " |";
    rule += "---|";
  }
  out += "\n" + rule + "\n";
  const auto row = [&](const std::string& name, auto get) {
    out += "| " + name + " |";
    for (const auto& r : runs) {
      out += " " + get(r) + " |";
    }
    out += "\n";
  };
  row("time in obstacle avoidance (s)", [](const RunFigures& r) { return number(r.oa_time_s); });
  row("max ‖e_p‖ during OA", [](const RunFigures& r) { return number(r.ep_max_oa); });
  row("RMS ‖e_p‖ during OA", [](const RunFigures& r) { return number(r.ep_rms_oa); });
  row("max ‖e_s‖ during OA (m²)", [](const RunFigures& r) { return number(r.es_max_oa); });
  row("‖e_s‖ recovery after OA (s)", [](const RunFigures& r) {
    return r.es_recovery_s < 0.0 ? std::string("never") : number(r.es_recovery_s);
  });
  row("min obstacle clearance (m)", [](const RunFigures& r) { return number(r.min_clearance_m); });
  row("contact", [](const RunFigures& r) { return std::string(r.contact ? "yes" : "no"); });
  row("mean ‖v_A‖, whole run (m/s)", [](const RunFigures& r) { return number(r.uav_speed_mean); });
  row("mean ‖v_A‖ during OA (m/s)",
      [](const RunFigures& r) { return number(r.uav_speed_mean_oa); });
  row("peak w_G", [](const RunFigures& r) { return number(r.peak_w_g); });
  return out;
}

std::vector<std::string> write_comparison(const std::vector<RunFigures>& figures,
                                          const std::vector<const RunSeries*>& runs,
                                          const std::vector<const summary::RunSummary*>& sums,
                                          const std::string& out_dir) {
  fs::create_directories(out_dir);
  std::vector<std::string> files;
  const auto open = [&](const std::string& name) {
    files.push_back((fs::path(out_dir) / name).string());
    return std::ofstream(files.back());
  };
  open("compare.md") << comparison_table(figures);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    auto f = open(std::string(1, static_cast<char>('a' + k)) + "_task.dat");
    f << "# " << figures[k].label << ": t e_p_norm e_s_norm v_a_norm w_g in_oa\n";
    f.precision(10);
    for (const TaskSample& x : runs[k]->task) {
      if (x.active == 0) {
        continue;
      }
      f << x.t << ' ' << x.e_p_norm << ' ' << x.e_s_norm << ' ' << x.v_a_norm << ' ' << x.w_g << ' '
        << (in_oa(*sums[k], x.t) ? 1 : 0) << '\n';
    }
  }
  {
    auto f = open("compare.gp");
    f << "set terminal png size 1000,900 font ',11'\nset output 'compare.png'\n"
         "set multiplot layout 3,1\nset grid\nset key top right\nset xlabel 'sim time (s)'\n";
    int object = 1;
    for (const auto& w : sums[0]->oa_windows()) {
      f << "set object " << object++ << " rect from " << w.start_s() << ", graph 0 to " << w.end_s()
        << ", graph 1 fc rgb 'red' fs solid 0.08 noborder behind\n";
    }
    const char* what[3][2] = {
        {"2", "||e_p|| (log scale)"}, {"3", "||e_s|| (m^2, log scale)"}, {"4", "||v_A|| (m/s)"}};
    for (int p = 0; p < 3; ++p) {
      f << (p < 2 ? "set logscale y\n" : "unset logscale y\n");
      f << "set title '" << what[p][1] << "; shaded: obstacle avoidance (" << figures[0].label
        << ")'\n";
      f << "plot ";
      for (std::size_t k = 0; k < runs.size(); ++k) {
        f << (k > 0 ? ", '" : "'") << static_cast<char>('a' + k) << "_task.dat' u 1:" << what[p][0]
          << " w l lw 2 t '" << figures[k].label << "'";
      }
      f << "\n";
    }
    f << "unset multiplot\n";
  }
  const std::string cmd = "cd '" + out_dir + "' && gnuplot compare.gp 2>gnuplot.log";
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0 && std::system(cmd.c_str()) == 0) {
    files.push_back((fs::path(out_dir) / "compare.png").string());
  }
  return files;
}

}  // namespace coop::coopctl
