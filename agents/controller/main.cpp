// coop_controller: the replaceable task controller process. Reads the localizer's estimates,
// every UGV's obstacle-avoidance term, the broadcast weighting gain and the mission; writes v_A,
// each v_G,i and the task status. Several instances may run: the command topics use EXCLUSIVE
// ownership, so the strongest live instance drives (hot standby). See README.md.
#include <chrono>
#include <functional>
#include <mutex>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "controller_core.hpp"
#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clear_on_exit.hpp"
#include "coop/runtime/options.hpp"
#include "coop/scenario/scenario.hpp"
#include "mission_io.hpp"

namespace {

using coop::controller::ControllerCore;

coop::controller::OaWriters::Key writer_key(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  coop::controller::OaWriters::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i] = h.value[i];
  }
  return k;
}

coop::controller::EstimateInput from_idl(const coop::RelativeEstimates& e) {
  coop::controller::EstimateInput in;
  in.sim_time_s = e.header().sim_time_s();
  const auto& q = e.uav_attitude();
  in.attitude = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
  const auto& w = e.uav_angular_velocity_rad_s();
  in.omega_body_rad_s = {w.x(), w.y(), w.z()};
  for (const auto& u : e.ugvs()) {
    coop::controller::EstimateInput::Ugv v;
    v.id = u.robot_id();
    v.position_c_m = {u.position_c_m().x(), u.position_c_m().y(), u.position_c_m().z()};
    v.localized = u.status() == coop::TRACK_TRACKING || u.status() == coop::TRACK_COASTING;
    in.ugvs.push_back(v);
  }
  return in;
}

void fill_status(const coop::controller::CycleResult& r, const ControllerCore& core,
                 const std::string& name, coop::TaskStatus& s) {
  s.controller(name);
  const auto scheme = r.scheme_used;
  s.scheme(scheme == coop::control::Scheme::kScheme1   ? coop::SCHEME_1
           : scheme == coop::control::Scheme::kScheme2 ? coop::SCHEME_2
                                                       : coop::SCHEME_2_ADAPTIVE);
  s.flags(r.flags);
  s.uav_attitude().w(r.attitude.w());
  s.uav_attitude().x(r.attitude.x());
  s.uav_attitude().y(r.attitude.y());
  s.uav_attitude().z(r.attitude.z());
  s.uav_angular_velocity_rad_s().x(r.omega_body_rad_s.x());
  s.uav_angular_velocity_rad_s().y(r.omega_body_rad_s.y());
  s.uav_angular_velocity_rad_s().z(r.omega_body_rad_s.z());
  s.w_g_wall_time_ns(r.w_G_wall_ns);
  s.cycle_time_us(r.cycle_time_us);
  auto vec3 = [](const Eigen::Vector3d& v, coop::Vector3& out) {
    out.x(v.x());
    out.y(v.y());
    out.z(v.z());
  };
  auto vec2 = [](const Eigen::Vector2d& v, coop::Vector2& out) {
    out.x(v.x());
    out.y(v.y());
  };
  vec3(r.v_A_m_s, s.v_a_m_s());
  s.ugvs().clear();
  const coop::control::StepOutput* out = r.output;
  if (out == nullptr) {
    s.code(coop::TASK_BAD_INPUT);
    return;
  }
  switch (out->status) {
    case coop::control::Status::kOk:
      s.code(coop::TASK_OK);
      break;
    case coop::control::Status::kBadInput:
      s.code(coop::TASK_BAD_INPUT);
      break;
    case coop::control::Status::kBadMission:
      s.code(coop::TASK_BAD_MISSION);
      break;
    case coop::control::Status::kTooFewUgvs:
      s.code(coop::TASK_TOO_FEW_UGVS);
      break;
    case coop::control::Status::kBehindCamera:
      s.code(coop::TASK_BEHIND_CAMERA);
      break;
    case coop::control::Status::kDegenerate:
      s.code(coop::TASK_DEGENERATE);
      break;
  }
  const auto& d = out->diagnostics;
  for (int i = 0; i < 3; ++i) {
    s.w_a()[static_cast<std::size_t>(i)] = d.w_A[i];
    s.e_p()[static_cast<std::size_t>(i)] = d.e_p[i];
  }
  s.w_g(d.w_G);
  vec2(d.sigma, s.sigma());
  s.gamma(d.gamma);
  s.e_s_norm_m2(d.e_s_norm_m2);
  s.eta(d.eta_m2);
  s.lambda2(d.lambda2_m2);
  s.det_j_pa(d.det_J_pA);
  s.residual(d.p1_residual);
  vec3(out->v_A_primary_m_s, s.v_a_p_m_s());
  vec3(out->v_A_formation_m_s, s.v_a_s_m_s());
  vec3(out->v_A_oa_m_s, s.v_a_oa_m_s());
  vec2(out->v_nav_m_s, s.v_nav_m_s());
  for (std::size_t i = 0; i < out->ugvs.size() && i < r.r_world_m.size(); ++i) {
    coop::UgvTaskEntry e;
    const auto& u = out->ugvs[i];
    e.robot_id(u.id);
    vec3(r.r_world_m[i], e.r_m());
    vec2(r.v_oa_m_s[i], e.v_oa_m_s());
    e.v_oa_wall_time_ns(r.v_oa_wall_ns[i]);
    vec2(u.v_m_s, e.v_g_m_s());
    vec2(u.v_primary_m_s, e.v_g_p_m_s());
    vec2(u.v_formation_m_s, e.v_g_s_m_s());
    e.e_s_m2(u.formation_error_m2);
    s.ugvs().push_back(e);
  }
  (void)core;
}

}  // namespace

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner(
      "coop_controller", "controller",
      "Task controller (replaceable; hot standby by ownership strength).");
  std::string kind = "multitask";
  std::string ugv_ids = "1,2,3,4";
  std::string scenario_path;
  int strength = 10;
  double rate_hz = 100.0;
  coop::controller::ControllerCoreConfig config;
  runner.options().add("kind", "controller implementation: multitask | uav_hold", &kind);
  runner.options().add("ugv-ids", "comma-separated robot ids of the team", &ugv_ids);
  runner.options().add("scenario",
                       "scenario file for the initial mission (else the mission "
                       "topic, else defaults)",
                       &scenario_path);
  runner.options().add("ownership-strength", "EXCLUSIVE ownership strength of the commands",
                       &strength);
  runner.options().add("rate", "how often to look for a new estimate, Hz", &rate_hz);
  runner.options().add("estimate-timeout", "older estimate: safe hold, s",
                       &config.estimate_timeout_s);
  runner.options().add("gain-timeout", "older weighting gain: fall back to Scheme 1, s",
                       &config.gain_timeout_s);
  runner.options().add("alive-timeout",
                       "a UGV whose v_oa stopped this long ago leaves the "
                       "active set, s",
                       &config.alive_timeout_s);
  runner.options().add("command-valid-for", "validity stamped on commands, s",
                       &config.command_valid_for_s);
  bool real_camera = false;
  runner.options().add_flag("tilted-camera",
                            "run the task in the real (tilted) camera frame instead of the "
                            "virtual level camera",
                            &real_camera);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    config.team_ids = coop::runtime::parse_id_list(ugv_ids, "--ugv-ids");
    config.virtual_level_camera = !real_camera;
    config.control.capacity = config.team_ids.size();
    config.gain_from_earlier_ticks = ctx.lockstep();
    coop::control::Mission mission;
    if (!scenario_path.empty()) {
      const auto scenario = coop::scenario::load_scenario_file(scenario_path);
      if (scenario.has_mission()) {
        mission = coop::controller::mission_from_scenario(scenario.mission());
      }
    }
    // The v_oa writers' liveliness lease, as the profile of this run sets it (presence: 250 ms;
    // presence_lockstep: 10 s), named when a UGV is dropped for lost liveliness.
    {
      eprosima::fastdds::dds::DataReaderQos qos;
      const std::string profile = std::string(coop::dds::topics::kObstacleAvoidance.info.qos);
      auto* sub = ctx.participant().subscriber();
      if (sub->get_datareader_qos_from_profile(
              profile + ctx.participant().endpoint_profile_suffix(), qos) ==
              coop::dds::ReturnCode_t::RETCODE_OK ||
          sub->get_datareader_qos_from_profile(profile, qos) ==
              coop::dds::ReturnCode_t::RETCODE_OK) {
        const auto& lease = qos.liveliness().lease_duration;
        config.liveliness_lease_s =
            lease == eprosima::fastrtps::c_TimeInfinite
                ? 0.0
                : static_cast<double>(lease.seconds) + static_cast<double>(lease.nanosec) * 1e-9;
      }
    }
    ControllerCore core(config, coop::controller::make_task_controller(kind, config.control),
                        mission);
    spdlog::info(
        "controller '{}' for UGVs {}, {}, ownership strength {}; UGV commands exclude "
        "v_oa (each UGV adds its own and the UAV compensates it)",
        kind, ugv_ids, coop::controller::scheme_name(core.mission().scheme), strength);
    spdlog::info(
        "active set: localized UGVs whose v_oa writer is alive (liveliness lease {} s) and whose "
        "v_oa is at most {} s of sim time old",
        config.liveliness_lease_s, config.alive_timeout_s);
    std::mutex mutex;
    auto& p = ctx.participant();
    coop::dds::WriterOptions own;
    own.ownership_strength = strength;
    coop::dds::Writer<coop::UavVelocityCommand> uav_cmd(p, coop::dds::topics::kUavVelocityCmd, own);
    coop::dds::Writer<coop::UgvVelocityCommand> ugv_cmd(p, coop::dds::topics::kUgvVelocityCmd, own);
    coop::dds::Writer<coop::TaskStatus> status(p, coop::dds::topics::kTaskStatus);
    std::set<std::uint32_t> warned_ids;
    coop::Header last_origin_header;
    // Realtime: set before the loop starts; one control cycle on each new estimate, run on the
    // reader's thread (under `mutex`) instead of waiting for the next loop tick.
    std::function<void()> on_new_estimate;
    coop::dds::Reader<coop::RelativeEstimates> estimates(
        p, coop::dds::topics::kEstimates,
        [&](const coop::RelativeEstimates& e, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          const std::uint64_t stored = core.estimates_stored();
          if (!core.on_estimate(from_idl(e))) {
            ctx.count_rejected();
          }
          if (core.estimates_stored() != stored) {
            last_origin_header = e.header();  // the commands derive from this one now
            if (on_new_estimate) {
              on_new_estimate();
            }
          }
        });
    // Each v_oa writer's publication handle -> the robots it publishes (from the samples), so
    // that its liveliness (MANUAL_BY_TOPIC, QoS "presence") drops them from the active set.
    coop::controller::OaWriters oa_writers;
    coop::dds::Reader<coop::ObstacleAvoidance> oa(
        p, coop::dds::topics::kObstacleAvoidance,
        [&](const coop::ObstacleAvoidance& m, const eprosima::fastdds::dds::SampleInfo& info) {
          std::lock_guard<std::mutex> lock(mutex);
          // Only an accepted sample maps its writer to the robot: a refused one (another
          // writer's bad or foreign sample) must not make that writer's liveliness the robot's.
          if (core.on_oa({m.robot_id(),
                          m.header().sim_time_s(),
                          m.header().wall_time_ns(),
                          {m.v_oa_m_s().x(), m.v_oa_m_s().y()}})) {
            oa_writers.note_sample(writer_key(info.publication_handle), m.robot_id());
          } else {
            ctx.count_rejected();
          }
        });
    // On a Fast DDS thread (its own, not the data one): same mutex as every other input.
    // A writer not mapped yet (no sample from it) maps to no robot: the event is ignored.
    oa.on_liveliness([&](const coop::dds::LivelinessEvent& e) {
      std::lock_guard<std::mutex> lock(mutex);
      for (std::uint32_t id : oa_writers.robots_of(writer_key(e.writer))) {
        spdlog::debug("coop/ugv/oa writer of UGV {} {}", id, e.alive ? "alive" : "not alive");
        core.on_ugv_liveliness(id, e.alive);
      }
    });
    coop::dds::Reader<coop::WeightingGain> gain(
        p, coop::dds::topics::kWeightingGain,
        [&](const coop::WeightingGain& g, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!core.on_gain({g.header().sim_time_s(), g.header().wall_time_ns(), g.w_g()})) {
            ctx.count_rejected();
          }
        });
    coop::controller::RevisionGate revisions;
    std::uint32_t applied_revision = 0;
    coop::dds::Reader<coop::MissionSettings> missions(
        p, coop::dds::topics::kMission,
        [&](const coop::MissionSettings& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!revisions.is_newer(m.revision())) {
            spdlog::debug("mission revision {} from {}: not newer than {}, ignored", m.revision(),
                          m.header().sender().to_string(), revisions.last());
            return;
          }
          std::string why;
          const auto before = core.mission().scheme;
          if (core.set_mission(coop::controller::mission_from_idl(m), &why)) {
            revisions.accept(m.revision());
            applied_revision = m.revision();
            spdlog::info("mission revision {} from {}: {}{}", m.revision(),
                         m.header().sender().to_string(),
                         coop::controller::scheme_name(core.mission().scheme),
                         before != core.mission().scheme ? " (scheme switched)" : "");
          } else {
            ctx.count_rejected();
            spdlog::warn("mission revision {} from {} rejected: {}; keeping the current one",
                         m.revision(), m.header().sender().to_string(), why);
          }
        });
    coop::dds::StepDriver driver(ctx, rate_hz);
    driver.input(estimates);
    driver.input(oa);
    driver.input(gain);
    driver.input(missions);
    driver.output(uav_cmd);
    driver.output(ugv_cmd);
    driver.output(status);
    ctx.set_state(coop::AGENT_RUNNING);

    coop::UavVelocityCommand uav_msg;
    coop::UgvVelocityCommand ugv_msg;
    coop::TaskStatus status_msg;
    bool safe_reported = false;
    const auto run_cycle = [&](double now_s) {  // under `mutex`
      for (std::uint32_t id : core.unknown_ids()) {
        if (warned_ids.insert(id).second) {
          spdlog::warn("ignoring robot id {}: not in the team ({})", id, ugv_ids);
        }
      }
      const coop::controller::CycleResult* r = core.cycle(now_s);
      if (r == nullptr) {
        return;
      }
      for (const std::string& event : r->events) {
        spdlog::info("{}", event);
      }
      const bool safe = (r->flags & coop::controller::kFlagSafeCommand) != 0;
      if (safe != safe_reported) {
        ctx.set_state(safe ? coop::AGENT_DEGRADED : coop::AGENT_RUNNING,
                      safe ? "safe command (see coop/controller/status)" : "");
        safe_reported = safe;
      }
      coop::Origin origin = last_origin_header.origin();
      // The UGVs' commands first: each one is the next hop of a camera-to-wheel chain.
      for (const auto& [id, v] : r->ugv_commands) {
        ugv_msg.header().sim_time_s(r->sim_time_s);
        ugv_msg.header().origin(origin);
        ugv_msg.robot_id(id);
        ugv_msg.velocity_m_s().x(v.x());
        ugv_msg.velocity_m_s().y(v.y());
        ugv_msg.valid_for_s(config.command_valid_for_s);
        ugv_cmd.write(ugv_msg);
      }
      uav_msg.header().sim_time_s(r->sim_time_s);
      uav_msg.header().origin(origin);
      uav_msg.velocity_m_s().x(r->v_A_m_s.x());
      uav_msg.velocity_m_s().y(r->v_A_m_s.y());
      uav_msg.velocity_m_s().z(r->v_A_m_s.z());
      uav_msg.yaw_rate_rad_s(0.0);
      uav_msg.valid_for_s(config.command_valid_for_s);
      uav_cmd.write(uav_msg);
      status_msg.header().sim_time_s(r->sim_time_s);
      status_msg.header().origin(origin);
      fill_status(*r, core, ctx.name(), status_msg);
      status_msg.mission_revision(applied_revision);
      status.write(status_msg);
    };
    // Cleared before run_cycle goes out of scope (the estimate reader outlives it).
    coop::runtime::ClearOnExit clear_on_exit{mutex, on_new_estimate};
    if (!ctx.lockstep()) {
      // The loop keeps looking at --rate for a stale estimate; in lockstep the StepDriver
      // protocol alone decides when a cycle runs.
      std::lock_guard<std::mutex> lock(mutex);
      on_new_estimate = [&] { run_cycle(driver.sim_time_s()); };
    }
    driver.run([&](double now_s) {
      std::lock_guard<std::mutex> lock(mutex);
      run_cycle(now_s);
    });
    return 0;
  });
}
