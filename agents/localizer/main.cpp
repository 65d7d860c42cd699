// coop_localizer: identifies and localizes every UGV, relative to the UAV camera, from the
// anonymous camera points, the UAV attitude / altitude / velocity and each UGV's odometry;
// publishes coop/localizer/estimates once per camera frame. The algorithm is
// coop::localizer::Localizer (localizer.hpp, README.md); this file only wires it to DDS.
#include <chrono>
#include <cstdio>
#include <deque>
#include <mutex>
#include <sstream>
#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/options.hpp"
#include "input_watch.hpp"
#include "localizer.hpp"
#include "translate.hpp"

namespace {

using coop::localizer::InputResult;

struct PendingFrame {
  coop::localizer::CameraFrame frame;
  coop::Origin origin;
};

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner(
      "coop_localizer", "localizer",
      "Identifies and localizes the UGVs in the camera frame from anonymous image points.");
  coop::localizer::LocalizerConfig config;
  std::string ugv_ids = "1,2,3,4";
  std::string camera_rotation;
  std::string camera_offset;
  double stale_timeout_s = 0.5;
  auto& opt = runner.options();
  opt.add("ugv-ids", "comma-separated robot ids of the team", &ugv_ids);
  std::string priors;
  std::string uav_start;
  double prior_sigma_m = 0.1;
  opt.add("prior", "known start placements: id:x:y:heading,... (world, m, rad; from the scenario)",
          &priors);
  opt.add("uav-start", "the UAV's start position x,y (world, m), for --prior", &uav_start);
  opt.add("prior-sigma", "standard deviation of the start placements, m", &prior_sigma_m);
  opt.add("camera-rotation", "R_BC row-major, 9 numbers (default: downward diag(1,-1,-1))",
          &camera_rotation);
  opt.add("camera-offset", "t_BC: camera centre in the body frame, m, 3 numbers (default 0)",
          &camera_offset);
  opt.add("feature-height", "height of the UGV markers above the ground, m",
          &config.feature_height_m);
  opt.add("pixel-sigma", "image point noise, px", &config.pixel_sigma_px);
  opt.add("attitude-sigma", "IMU attitude error, rad", &config.attitude_sigma_rad);
  opt.add("altimeter-sigma", "altimeter error, m", &config.altimeter_sigma_m);
  opt.add("velocity-sigma", "UAV velocity sensor error, m/s", &config.uav_velocity_sigma_m_s);
  opt.add("gate-chi2", "association gate (chi^2, 2 dof)", &config.gate_chi2);
  opt.add("lost-after", "a track not updated for this long is LOST, s", &config.lost_after_s);
  opt.add("reacquire-hits", "gated hits that re-confirm a LOST track", &config.reacquire_hits);
  opt.add("identity-window", "trajectory compared with the odometry, s", &config.identity_window_s);
  opt.add("identity-min-window", "shortest such trajectory, s", &config.identity_min_window_s);
  opt.add("identity-margin", "chi^2 by which every alternative identity must be worse",
          &config.identity_margin);
  opt.add("registration-sigma", "residual per point beyond the camera noise, m",
          &config.registration_sigma_m);
  opt.add("stale-timeout", "an input silent this long is stale, s", &stale_timeout_s);

  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    config.ugv_ids = coop::runtime::parse_id_list(ugv_ids, "--ugv-ids");
    if (!camera_rotation.empty()) {
      const auto r = coop::localizer::parse_numbers(camera_rotation, 9, "--camera-rotation");
      config.R_BC = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
    }
    if (!camera_offset.empty()) {
      const auto t = coop::localizer::parse_numbers(camera_offset, 3, "--camera-offset");
      config.t_BC_m = Eigen::Vector3d(t[0], t[1], t[2]);
    }
    config.attitude_timeout_s = config.altimeter_timeout_s = config.velocity_timeout_s =
        config.odometry_timeout_s = stale_timeout_s;
    coop::localizer::Localizer localizer(config);  // refuses a bad parameter, naming it
    if (!priors.empty()) {
      double ux = 0.0;
      double uy = 0.0;
      if (std::sscanf(uav_start.c_str(), "%lf,%lf", &ux, &uy) != 2) {
        throw std::invalid_argument("--prior needs --uav-start x,y");
      }
      std::stringstream list(priors);
      for (std::string item; std::getline(list, item, ',');) {
        unsigned id = 0;
        double x = 0.0;
        double y = 0.0;
        double heading = 0.0;
        if (std::sscanf(item.c_str(), "%u:%lf:%lf:%lf", &id, &x, &y, &heading) != 4 ||
            !localizer.seed(id, {x - ux, y - uy}, prior_sigma_m, heading)) {
          throw std::invalid_argument("--prior: '" + item +
                                      "' is not id:x:y:heading of a team robot");
        }
      }
      spdlog::info("start placements known for {}: identities confirmed by the first frames",
                   priors);
    }

    std::mutex mutex;
    std::deque<PendingFrame> pending;
    coop::localizer::InputWatch watch(stale_timeout_s);
    for (const char* name : {"camera", "imu", "altimeter", "velocity"}) {
      watch.expect(name);
    }
    for (std::uint32_t id : config.ugv_ids) {
      watch.expect("odometry " + std::to_string(id));
    }
    coop::dds::StepDriver driver(ctx, ctx.lockstep() ? 10000.0 : 20.0);
    coop::dds::Writer<coop::RelativeEstimates> writer(ctx.participant(),
                                                      coop::dds::topics::kEstimates);
    driver.output(writer);
    const auto now_s = [&] { return ctx.lockstep() ? driver.sim_time_s() : steady_s(); };
    std::string summary = "no camera frame yet";

    const auto refuse = [&](const std::string& stream, InputResult r) {
      ctx.count_rejected();
      if (watch.first_rejection(stream + ": " + coop::localizer::to_string(r))) {
        spdlog::warn("{} sample rejected: {} (counted; logged once)", stream,
                     coop::localizer::to_string(r));
      }
    };
    const auto process = [&](const PendingFrame& p) {
      InputResult r = InputResult::kAccepted;
      const auto est = localizer.on_camera(p.frame, &r);
      if (!est) {
        refuse("camera", r);
        return;
      }
      coop::RelativeEstimates msg;
      coop::localizer::to_idl(*est, msg);
      msg.header().sim_time_s(p.frame.time_s);
      msg.header().origin(p.origin);
      writer.write(msg);
      int tracking = 0;
      for (const auto& u : est->ugvs) {
        tracking += u.status == coop::localizer::TrackStatus::kTracking ? 1 : 0;
      }
      summary = "tracking " + std::to_string(tracking) + "/" + std::to_string(est->ugvs.size());
    };

    coop::dds::Reader<coop::Imu> imu(
        ctx.participant(), coop::dds::topics::kImu,
        [&](const coop::Imu& s, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          watch.seen("imu", now_s());
          const InputResult r = localizer.on_attitude(coop::localizer::from_idl(s));
          if (r != InputResult::kAccepted) {
            refuse("imu", r);
          }
        });
    coop::dds::Reader<coop::Altimeter> altimeter(
        ctx.participant(), coop::dds::topics::kAltimeter,
        [&](const coop::Altimeter& s, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          watch.seen("altimeter", now_s());
          const InputResult r = localizer.on_altitude(coop::localizer::from_idl(s));
          if (r != InputResult::kAccepted) {
            refuse("altimeter", r);
          }
        });
    coop::dds::Reader<coop::VelocitySensor> velocity(
        ctx.participant(), coop::dds::topics::kVelocitySensor,
        [&](const coop::VelocitySensor& s, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          watch.seen("velocity", now_s());
          const InputResult r = localizer.on_velocity(coop::localizer::from_idl(s));
          if (r != InputResult::kAccepted) {
            refuse("velocity", r);
          }
        });
    coop::dds::Reader<coop::Odometry> odometry(
        ctx.participant(), coop::dds::topics::kOdometry,
        [&](const coop::Odometry& s, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          const std::string stream = "odometry " + std::to_string(s.robot_id());
          const InputResult r = localizer.on_odometry(coop::localizer::from_idl(s));
          if (r != InputResult::kAccepted) {
            refuse(stream, r);
          } else {
            watch.seen(stream, now_s());
          }
        });
    coop::dds::Reader<coop::CameraFeatures> camera(
        ctx.participant(), coop::dds::topics::kCamera,
        [&](const coop::CameraFeatures& s, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          watch.seen("camera", now_s());
          pending.push_back({coop::localizer::from_idl(s), s.header().origin()});
          if (!ctx.lockstep()) {
            process(pending.front());
            pending.pop_front();
          }
        });
    driver.input(imu);
    driver.input(altimeter);
    driver.input(velocity);
    driver.input(odometry);
    driver.input(camera);
    ctx.set_state(coop::AGENT_RUNNING);

    // Lockstep: a frame of tick k is processed at tick k+1 unless the UGV agents are named in
    // --lockstep-after, so that the odometry it needs (published by them in tick k) is in.
    const bool same_tick = !ctx.options().lockstep_after.empty();
    double previous_step_s = -1.0;
    bool degraded = false;
    driver.run(
        [&](double sim_time_s) {
          std::lock_guard<std::mutex> lock(mutex);
          const double horizon = same_tick ? sim_time_s : previous_step_s;
          while (!pending.empty() && pending.front().frame.time_s <= horizon + 1e-9) {
            process(pending.front());
            pending.pop_front();
          }
          previous_step_s = sim_time_s;
          for (const auto& [name, stale] : watch.update(now_s())) {
            if (stale) {
              ctx.count_stale();
              spdlog::warn("input {} is stale (nothing for {} s)", name, stale_timeout_s);
            } else {
              spdlog::info("input {} is fresh again", name);
            }
          }
          std::string detail = summary;
          const auto stale = watch.stale();
          if (!stale.empty()) {
            detail = "stale:";
            for (const std::string& s : stale) {
              detail += " " + s + ",";
            }
            detail.pop_back();
          }
          if (stale.empty() == degraded) {
            degraded = !stale.empty();
            ctx.set_state(degraded ? coop::AGENT_DEGRADED : coop::AGENT_RUNNING, detail);
          } else {
            ctx.set_detail(detail);
          }
        },
        /*require_clock=*/false);
    return 0;
  });
}
