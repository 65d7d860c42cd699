#include "report.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "coop/mcap/reader.hpp"
#include "sensorsPubSubTypes.h"
#include "simPubSubTypes.h"
#include "taskPubSubTypes.h"

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;

template <class PubSub>
bool decode(const mcap::MessageView& m, typename PubSub::type& out) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(m.size));
  std::memcpy(payload.data, m.data, m.size);
  payload.length = static_cast<std::uint32_t>(m.size);
  return type.deserialize(&payload, &out);
}

double norm3(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

/// Camera footprint corners on the ground (z = 0) at one truth sample, default mounting.
std::vector<std::array<double, 2>> footprint(const RunSeries& run, const TruthSample& s) {
  const double w = s.attitude[0], x = s.attitude[1], y = s.attitude[2], z = s.attitude[3];
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  std::vector<std::array<double, 2>> out;
  const double corners[5][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}, {1, 1}};
  for (const auto& c : corners) {
    // Camera ray (optical frame) -> body with R_BC = diag(1, -1, -1) -> world.
    const double rc[3] = {c[0] * run.tan_half_fov_x, c[1] * run.tan_half_fov_y, 1.0};
    const double rb[3] = {rc[0], -rc[1], -rc[2]};
    double rw[3];
    for (int i = 0; i < 3; ++i) rw[i] = R[i][0] * rb[0] + R[i][1] * rb[1] + R[i][2] * rb[2];
    if (rw[2] >= -1e-6) continue;
    const double lambda = -s.uav[2] / rw[2];
    out.push_back({s.uav[0] + lambda * rw[0], s.uav[1] + lambda * rw[1]});
  }
  return out;
}

}  // namespace

RunSeries load_run(const std::string& path) {
  RunSeries run;
  mcap::Reader reader = mcap::Reader::open(path);
  const std::string task_topic = "coop/controller/status";
  const mcap::ScanReport report = reader.scan([&](const mcap::MessageView& m) {
    ++run.records;
    const std::string& topic = m.channel->topic;
    if (topic == task_topic) {
      TaskStatus s;
      if (!decode<TaskStatusPubSubType>(m, s)) return;
      TaskSample x;
      x.t = s.header().sim_time_s();
      for (int i = 0; i < 3; ++i)
        x.e_p[static_cast<std::size_t>(i)] = s.e_p()[static_cast<std::size_t>(i)];
      x.e_p_norm = norm3(x.e_p[0], x.e_p[1], x.e_p[2]);
      x.e_s_norm = s.e_s_norm_m2();
      x.w_g = s.w_g();
      x.v_a_norm = norm3(s.v_a_m_s().x(), s.v_a_m_s().y(), s.v_a_m_s().z());
      x.active = static_cast<std::uint32_t>(s.ugvs().size());
      x.flags = s.flags();
      for (const auto& u : s.ugvs()) {
        x.ugv_speed[u.robot_id()] =
            std::hypot(u.v_g_m_s().x() + u.v_oa_m_s().x(), u.v_g_m_s().y() + u.v_oa_m_s().y());
      }
      run.task.push_back(std::move(x));
    } else if (topic == "coop/sim/ground_truth") {
      GroundTruth g;
      if (!decode<GroundTruthPubSubType>(m, g)) return;
      TruthSample x;
      x.t = g.header().sim_time_s();
      x.uav = {g.uav().position_m().x(), g.uav().position_m().y(), g.uav().position_m().z()};
      x.attitude = {g.uav().attitude().w(), g.uav().attitude().x(), g.uav().attitude().y(),
                    g.uav().attitude().z()};
      for (const auto& u : g.ugvs()) {
        x.ugvs[u.robot_id()] = {u.position_m().x(), u.position_m().y()};
        x.contact = x.contact || u.in_contact();
      }
      if (run.obstacles.empty()) {
        for (const auto& o : g.obstacles()) {
          run.obstacles.push_back({o.center_m().x(), o.center_m().y(), o.radius_m()});
        }
      }
      run.truth.push_back(std::move(x));
    } else if (topic == "coop/weighting/gain") {
      WeightingGain w;
      if (decode<WeightingGainPubSubType>(m, w)) {
        run.max_v_oa.emplace_back(w.header().sim_time_s(), w.max_v_oa_m_s());
      }
    } else if (topic == "coop/uav/camera" && run.records < 100000) {
      CameraFeatures c;
      if (decode<CameraFeaturesPubSubType>(m, c) && c.fx_px() > 0 && c.fy_px() > 0) {
        run.tan_half_fov_x = 0.5 * c.width_px() / c.fx_px();
        run.tan_half_fov_y = 0.5 * c.height_px() / c.fy_px();
      }
    }
  });
  run.truncated = report.truncated;
  run.warnings = report.warnings;
  for (const auto& e : report.errors) run.warnings.push_back("error: " + e);
  for (const auto& md : reader.metadata()) {
    const auto it = md.entries.find("scenario");
    if (it != md.entries.end()) run.scenario = it->second;
    const auto seed = md.entries.find("seed");
    if (seed != md.entries.end() && !seed->second.empty()) {
      try {
        run.seed = std::stoull(seed->second);
      } catch (const std::exception&) {
        run.warnings.push_back("metadata seed '" + seed->second + "' is not a number");
      }
    }
  }
  const auto by_time = [](const auto& a, const auto& b) { return a.t < b.t; };
  std::stable_sort(run.task.begin(), run.task.end(), by_time);
  std::stable_sort(run.truth.begin(), run.truth.end(), by_time);
  std::stable_sort(run.max_v_oa.begin(), run.max_v_oa.end());
  return run;
}

summary::RunSummary summarize(const RunSeries& run) {
  summary::RunSummary s;
  s.set_scenario(run.scenario);
  s.set_seed(run.seed);
  s.set_records(run.records);
  if (!run.task.empty()) {
    s.set_duration_s(run.task.back().t - run.task.front().t);
    // Initial figures: the first cycle that ran the task (the first ones may be safe holds
    // while the localizer confirms identities).
    const auto first = std::find_if(run.task.begin(), run.task.end(),
                                    [](const TaskSample& x) { return x.active > 0; });
    const TaskSample& initial = first != run.task.end() ? *first : run.task.front();
    s.set_ep_norm_initial(initial.e_p_norm);
    s.set_ep_norm_final(run.task.back().e_p_norm);
    s.set_es_norm_initial(initial.e_s_norm);
    s.set_es_norm_final(run.task.back().e_s_norm);
    double speed = 0.0;
    double peak_wg = 0.0;
    for (const auto& x : run.task) {
      speed += x.v_a_norm;
      peak_wg = std::max(peak_wg, x.w_g);
    }
    s.set_mean_uav_speed_m_s(speed / static_cast<double>(run.task.size()));
    s.set_peak_w_g(peak_wg);
  }
  // Obstacle-avoidance windows: where some |v_oa| > 0 (merging gaps shorter than 0.2 s).
  std::vector<std::pair<double, double>> windows;
  for (const auto& [t, v] : run.max_v_oa) {
    if (v <= 1e-9) continue;
    if (!windows.empty() && t - windows.back().second < 0.2) {
      windows.back().second = t;
    } else {
      windows.emplace_back(t, t);
    }
  }
  double max_ep = 0.0;
  double max_es = 0.0;
  for (const auto& [a, b] : windows) {
    auto* w = s.add_oa_windows();
    w->set_start_s(a);
    w->set_end_s(b);
    for (const auto& x : run.task) {
      if (x.t >= a && x.t <= b) {
        max_ep = std::max(max_ep, x.e_p_norm);
        max_es = std::max(max_es, x.e_s_norm);
      }
    }
  }
  s.set_ep_norm_max_during_oa(max_ep);
  s.set_es_norm_max_during_oa(max_es);
  s.set_es_recovery_time_s(-1.0);
  if (!windows.empty() && max_es > 0.0) {
    const double end = windows.back().second;
    double recovered = -1.0;
    for (const auto& x : run.task) {
      if (x.t <= end) continue;
      if (x.e_s_norm < 0.01 * max_es) {
        if (recovered < 0.0) recovered = x.t;
      } else {
        recovered = -1.0;
      }
    }
    if (recovered >= 0.0) s.set_es_recovery_time_s(recovered - end);
  }
  double min_clear = 1e9;
  double min_dist = 1e9;
  for (const auto& x : run.truth) {
    for (auto i = x.ugvs.begin(); i != x.ugvs.end(); ++i) {
      for (const auto& o : run.obstacles) {
        min_clear = std::min(min_clear, std::hypot(i->second[0] - o[0], i->second[1] - o[1]) -
                                            o[2] - run.ugv_radius_m);
      }
      for (auto j = std::next(i); j != x.ugvs.end(); ++j) {
        min_dist = std::min(min_dist,
                            std::hypot(i->second[0] - j->second[0], i->second[1] - j->second[1]));
      }
    }
  }
  s.set_min_obstacle_clearance_m(min_clear < 1e8 ? min_clear : 0.0);
  s.set_min_ugv_distance_m(min_dist < 1e8 ? min_dist : 0.0);
  return s;
}

std::vector<std::string> write_report(const RunSeries& run, const summary::RunSummary& summary,
                                      const std::string& out_dir) {
  fs::create_directories(out_dir);
  std::vector<std::string> files;
  const auto open = [&](const std::string& name) {
    files.push_back((fs::path(out_dir) / name).string());
    return std::ofstream(files.back());
  };
  {
    std::string json;
    google::protobuf::util::JsonPrintOptions options;
    options.add_whitespace = true;
    options.always_print_primitive_fields = true;
    options.preserve_proto_field_names = true;
    (void)google::protobuf::util::MessageToJsonString(summary, &json, options);
    open("summary.json") << json;
  }
  std::vector<std::uint32_t> ids;
  if (!run.truth.empty()) {
    for (const auto& [id, p] : run.truth.front().ugvs) ids.push_back(id);
  }
  {
    auto f = open("task.dat");
    f << "# t e_p_norm e_p0 e_p1 e_p2 e_s_norm w_g v_a_norm active";
    for (auto id : ids) f << " ugv" << id << "_speed";
    f << "\n";
    f.precision(10);
    for (const auto& x : run.task) {
      f << x.t << ' ' << x.e_p_norm << ' ' << x.e_p[0] << ' ' << x.e_p[1] << ' ' << x.e_p[2] << ' '
        << x.e_s_norm << ' ' << x.w_g << ' ' << x.v_a_norm << ' ' << x.active;
      for (auto id : ids) {
        const auto it = x.ugv_speed.find(id);
        f << ' ' << (it == x.ugv_speed.end() ? NAN : it->second);
      }
      f << '\n';
    }
  }
  {
    auto f = open("oa.dat");
    f << "# t max_v_oa\n";
    for (const auto& [t, v] : run.max_v_oa) f << t << ' ' << v << '\n';
  }
  {
    auto f = open("trajectories.dat");
    f.precision(8);
    f << "# index 0: UAV x y; index k: UGV ids[k-1] x y\n";
    for (const auto& x : run.truth) f << x.uav[0] << ' ' << x.uav[1] << '\n';
    for (auto id : ids) {
      f << "\n\n";
      for (const auto& x : run.truth) {
        const auto it = x.ugvs.find(id);
        if (it != x.ugvs.end()) f << it->second[0] << ' ' << it->second[1] << '\n';
      }
    }
  }
  {
    auto f = open("footprints.dat");
    double next = 0.0;
    for (const auto& x : run.truth) {
      if (x.t + 1e-9 < next) continue;
      next = x.t + 5.0;
      for (const auto& c : footprint(run, x)) f << c[0] << ' ' << c[1] << '\n';
      f << "\n";
    }
    auto g = open("obstacles.dat");
    for (const auto& o : run.obstacles) g << o[0] << ' ' << o[1] << ' ' << o[2] << '\n';
  }
  {
    auto f = open("plot.gp");
    f << "set terminal png size 1000,560 font ',11'\nset grid\nset key outside right\n"
         "set xlabel 'sim time (s)'\n";
    f << "set output 'primary_error.png'\nset title 'primary task error e_p'\n"
         "set ylabel 'e_p'\nplot 'task.dat' u 1:3 w l t 'e_{p,1} (centroid x)', '' u 1:4 w l t "
         "'e_{p,2} (centroid y)', '' u 1:5 w l t 'e_{p,3} (variance)', '' u 1:2 w l lw 2 t "
         "'||e_p||'\n";
    f << "set output 'primary_error_log.png'\nset logscale y\nset title '||e_p|| (log scale)'\n"
         "plot 'task.dat' u 1:2 w l lw 2 t '||e_p||'\nunset logscale y\n";
    f << "set output 'formation_error.png'\nset title 'formation error'\nset ylabel '||e_s|| (m^2)'"
         "\nplot 'task.dat' u 1:6 w l lw 2 t '||e_s||'\n";
    f << "set output 'velocity_norms.png'\nset title 'velocity input norms'\n"
         "set ylabel 'm/s'\nplot 'task.dat' u 1:8 w l lw 2 t '||v_A||'";
    for (std::size_t k = 0; k < ids.size(); ++k) {
      f << ", '' u 1:" << 10 + k << " w l t '||v_{G," << ids[k] << "}+v_{oa," << ids[k] << "}||'";
    }
    f << "\n";
    f << "set output 'weighting.png'\nset title 'weighting gain and obstacle avoidance'\n"
         "set ylabel 'w_G'\nset y2label 'max ||v_{oa}|| (m/s)'\nset y2tics\n"
         "plot 'task.dat' u 1:7 w l lw 2 t 'w_G', 'oa.dat' u 1:2 axes x1y2 w l t 'max ||v_{oa}||'\n"
         "unset y2tics\nunset y2label\n";
    f << "set output 'topdown.png'\nset title 'top-down view (ground truth)'\nset size ratio -1\n"
         "set xlabel 'x (m)'\nset ylabel 'y (m)'\n"
         "plot 'trajectories.dat' index 0 w l lw 2 t 'UAV', 'footprints.dat' w l lc rgb 'gray' t "
         "'camera footprint (every 5 s)', 'obstacles.dat' u 1:2:3 w circles fs solid 0.3 lc rgb "
         "'red' t 'obstacles'";
    for (std::size_t k = 0; k < ids.size(); ++k) {
      f << ", 'trajectories.dat' index " << k + 1 << " w l t 'UGV " << ids[k] << "'";
    }
    f << "\n";
  }
  const std::string cmd = "cd '" + out_dir + "' && gnuplot plot.gp 2>gnuplot.log";
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0 && std::system(cmd.c_str()) == 0) {
    for (const char* png : {"primary_error.png", "primary_error_log.png", "formation_error.png",
                            "velocity_norms.png", "weighting.png", "topdown.png"}) {
      files.push_back((fs::path(out_dir) / png).string());
    }
  }
  return files;
}

}  // namespace coop::coopctl
