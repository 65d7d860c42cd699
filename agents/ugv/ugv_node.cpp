#include "ugv_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include <spdlog/spdlog.h>

#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clear_on_exit.hpp"
#include "coop/runtime/decimator.hpp"
#include "step_plan.hpp"
#include "ugv_translate.hpp"

namespace coop::ugv {
namespace {

using eprosima::fastdds::dds::SampleInfo;

/// Counts every refused sample on coop/status and logs the first of each (input, reason);
/// samples of other robots on the shared keyed topics are not refusals (the topics carry the
/// whole team, and only the controller and the simulator know which ids exist): the first is
/// mentioned once per topic, each other id once per topic at debug level (64 ids at most).
class InputLog {
 public:
  InputLog(dds::AgentContext& ctx, std::uint32_t id) : ctx_(ctx), id_(id) {}
  void note(const char* topic, std::uint32_t sample_id, InputResult r) {
    if (r == InputResult::kAccepted) {
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (r == InputResult::kOtherRobot) {
      // Keyed by the (static) topic name pointer and the id: no allocation once each is known.
      if (foreign_topics_.insert(topic).second) {
        spdlog::info(
            "{} also carries other robots' samples (first: robot {}); robot {} ignores "
            "them",
            topic, sample_id, id_);
      }
      if (foreign_.size() < kMaxForeign && foreign_.insert({topic, sample_id}).second) {
        spdlog::debug("{}: samples of robot {} are not for robot {}: ignored", topic, sample_id,
                      id_);
      }
      return;
    }
    ctx_.count_rejected();
    if (logged_.insert(std::string(topic) + ": " + to_string(r)).second) {
      spdlog::warn("rejected {} sample: {} (further ones are only counted in coop/status)", topic,
                   to_string(r));
    }
  }

 private:
  dds::AgentContext& ctx_;
  std::uint32_t id_;
  std::mutex mutex_;
  std::set<std::string> logged_;
  static constexpr std::size_t kMaxForeign = 64;
  std::set<const char*> foreign_topics_;
  std::set<std::pair<const char*, std::uint32_t>> foreign_;
};

/// Publishes the agent state for a driver output when it changes (the details are string
/// literals, so the comparison is by pointer and nothing is allocated per step).
class StateReporter {
 public:
  explicit StateReporter(dds::AgentContext& ctx) : ctx_(ctx) {}
  void report(const DriverOutput& out) {
    switch (out.mode) {
      case DriverMode::kWaitingForEncoders:
        set(AGENT_STARTING, to_string(out.mode));
        return;
      case DriverMode::kTracking:
        if (!out.scan_fresh) {
          set(AGENT_DEGRADED, "laser scan stale: no obstacle avoidance");
        } else {
          set(AGENT_RUNNING, "");
        }
        return;
      case DriverMode::kStoppedNoCommand:
      case DriverMode::kStoppedStaleCommand:
      case DriverMode::kStoppedStaleEncoders:
        set(AGENT_SAFE, to_string(out.mode));
        return;
    }
  }

 private:
  void set(AgentState state, const char* detail) {
    if (state != state_ || detail != detail_) {
      state_ = state;
      detail_ = detail;
      ctx_.set_state(state, detail);
    }
  }

  dds::AgentContext& ctx_;
  AgentState state_ = AGENT_STOPPING;
  const char* detail_ = nullptr;
};

}  // namespace

int run_ugv_agent(dds::AgentContext& ctx, const UgvAgentOptions& options) {
  const std::uint32_t id = options.config.robot_id;
  ctx.set_robot_id(id);
  std::mutex mutex;
  Driver driver(options.config);  // refuses a bad parameter or policy, naming it
  InputLog log(ctx, id);
  coop::Origin command_origin;
  coop::Origin encoder_origin;
  coop::Origin scan_origin;

  auto& p = ctx.participant();
  dds::StepDriver step_driver(ctx, options.rate_hz);
  std::unique_ptr<dds::Writer<coop::WheelSpeedCommand>> wheel_writer;
  std::unique_ptr<dds::Writer<coop::UgvVelocityCommand>> actuation_writer;
  if (options.ideal_kinematics) {
    actuation_writer =
        std::make_unique<dds::Writer<coop::UgvVelocityCommand>>(p, dds::topics::kUgvActuation);
    step_driver.output(*actuation_writer);
  } else {
    wheel_writer =
        std::make_unique<dds::Writer<coop::WheelSpeedCommand>>(p, dds::topics::kWheelCmd);
    step_driver.output(*wheel_writer);
  }
  dds::Writer<coop::Odometry> odometry_writer(p, dds::topics::kOdometry);
  dds::Writer<coop::ObstacleAvoidance> oa_writer(p, dds::topics::kObstacleAvoidance);
  step_driver.output(odometry_writer);
  step_driver.output(oa_writer);
  coop::Odometry odometry_msg;
  // Realtime: odometry goes out as each encoder sample is integrated (one per sample, whenever
  // the loop's steps fall); lockstep: in the tick's step, where the StepDriver protocol orders it.
  const bool odometry_on_arrival = !ctx.lockstep();
  const auto publish_odometry = [&] {
    to_idl(driver.odometry(), id, odometry_msg);
    odometry_msg.header().origin(encoder_origin);
    odometry_writer.write(odometry_msg);
  };

  // Realtime: set before the loop starts, run on the readers' thread (under `mutex`): a command
  // step on each accepted command, so the wheels act on it now rather than at the next loop
  // tick, and the full step after each accepted encoder sample (step_plan.hpp).
  std::function<void()> on_command;
  std::function<void()> on_encoder_step;
  double encoder_sample_s = 0.0;  // the last accepted encoder sample's sim time (under `mutex`)
  // Realtime: only this robot's samples of the team-wide keyed topics (robot_filter.hpp), so N
  // UGVs do not each receive all N robots' streams. Lockstep reads them all: the tick marks name
  // the writers' last samples, which may be another robot's.
  dds::ReaderOptions mine;
  if (!ctx.lockstep()) {
    mine.robot_id = id;
  }
  dds::Reader<coop::UgvVelocityCommand> command(
      p, dds::topics::kUgvVelocityCmd,
      [&](const coop::UgvVelocityCommand& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        const InputResult r = driver.set_command(from_idl(m));
        if (r == InputResult::kAccepted) {
          command_origin = m.header().origin();
        }
        log.note(dds::topics::kUgvVelocityCmd.info.name.data(), m.robot_id(), r);
        if (r == InputResult::kAccepted && on_command) {
          on_command();
        }
      },
      mine);
  dds::Reader<coop::WheelEncoders> encoders(
      p, dds::topics::kEncoders,
      [&](const coop::WheelEncoders& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        const InputResult r = driver.set_encoders(from_idl(m));
        if (r == InputResult::kAccepted) {
          encoder_origin = m.header().origin();
          encoder_sample_s = m.header().sim_time_s();
          if (odometry_on_arrival) {
            publish_odometry();
          }
          if (on_encoder_step) {
            on_encoder_step();
          }
        }
        log.note(dds::topics::kEncoders.info.name.data(), m.robot_id(), r);
      },
      mine);
  dds::Reader<coop::LaserScan> scan(
      p, dds::topics::kLaserScan,
      [&](const coop::LaserScan& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        const InputResult r = driver.set_scan(from_idl(m));
        if (r == InputResult::kAccepted) {
          scan_origin = m.header().origin();
        }
        log.note(dds::topics::kLaserScan.info.name.data(), m.robot_id(), r);
      },
      mine);
  step_driver.input(command);
  step_driver.input(encoders);
  step_driver.input(scan);
  spdlog::info(
      "robot {}: start ({:.3f}, {:.3f}) m, heading {:.3f} rad; {} Hz; obstacle avoidance '{}' "
      "added on board to v_G (published on {}); {}",
      id, options.start_m.x(), options.start_m.y(), options.config.initial_heading_rad,
      options.rate_hz, options.config.oa_policy, dds::topics::kObstacleAvoidance.info.name,
      options.ideal_kinematics ? "ideal kinematics: v_G + v_oa on coop/sim/ugv_velocity"
                               : "wheel speeds on coop/ugv/wheel_cmd");

  coop::WheelSpeedCommand wheel_msg;
  coop::UgvVelocityCommand actuation_msg;
  coop::ObstacleAvoidance oa_msg;
  std::uint64_t stale_seen = 0;
  StateReporter state(ctx);
  // One step, its wheel command when `wheels`, and odometry when new; full steps (not a command
  // step) also publish v_oa and the state. Under `mutex`.
  runtime::Decimator oa_gate(options.oa_rate_hz);  // v_oa's rate on the wire (--oa-rate)
  if (options.oa_rate_hz > 0.0 && options.oa_rate_hz < options.rate_hz) {
    spdlog::info("v_oa published at {} Hz (every step applies it on board)", options.oa_rate_hz);
  }
  const auto step_and_publish = [&](double now_s, bool full, bool wheels) {
    const DriverOutput& out = driver.step(now_s);
    ctx.count_stale(driver.stale_events() - stale_seen);
    stale_seen = driver.stale_events();
    const coop::Origin origin = out.command_fresh ? command_origin : coop::Origin{};
    if (wheels && options.ideal_kinematics) {
      to_idl(out.feature_velocity_m_s, id, now_s, actuation_msg);
      actuation_msg.header().origin(origin);
      actuation_writer->write(actuation_msg);
    } else if (wheels) {
      to_idl(out.drive.wheels, id, now_s, wheel_msg);
      wheel_msg.header().origin(origin);
      wheel_writer->write(wheel_msg);
    }
    if (out.odometry_new && !odometry_on_arrival) {
      publish_odometry();
    }
    if (!full) {
      return;
    }
    if (oa_gate.due(now_s)) {
      to_idl(out, id, now_s, oa_msg);
      oa_msg.header().origin(out.scan_fresh ? scan_origin : coop::Origin{});
      oa_writer.write(oa_msg);
    }
    state.report(out);
  };
  // Realtime only. Idle ticks: (k + 1) periods within half the encoder timeout, at most 5
  // periods (50 ms at 100 Hz with the 0.1 s timeout), so a robot whose encoders stop is still
  // stopped on time (step_plan.hpp).
  const double half_timeout_periods = 0.5 * options.config.encoder_timeout_s * options.rate_hz;
  const auto idle_ticks =
      static_cast<unsigned>(std::clamp(std::floor(half_timeout_periods + 1e-9) - 1.0, 0.0, 4.0));
  StepPlan plan(options.rate_hz, idle_ticks);
  if (!ctx.lockstep() && idle_ticks > 0) {
    spdlog::info("loop: up to {} idle tick(s) left out while the encoders step the robot",
                 idle_ticks);
  }
  // Cleared before step_and_publish and plan go out of scope (the readers outlive them).
  runtime::ClearOnExit clear_on_command{mutex, on_command};
  runtime::ClearOnExit clear_on_encoder_step{mutex, on_encoder_step};
  if (!ctx.lockstep()) {  // in lockstep the StepDriver protocol alone decides when to step
    std::lock_guard<std::mutex> lock(mutex);
    on_command = [&] {
      step_and_publish(step_driver.sim_time_s(), false, true);
      plan.on_command_step();
    };
    on_encoder_step = [&] {
      const double now_s = step_driver.sim_time_s();
      const StepPlan::Step step = plan.on_encoders(now_s, encoder_sample_s);
      if (step.run) {
        step_and_publish(now_s, true, step.wheels);
      }
    };
  }
  step_driver.run([&](double now_s) {
    std::lock_guard<std::mutex> lock(mutex);
    if (ctx.lockstep()) {
      step_and_publish(now_s, true, true);
      return;
    }
    const StepPlan::Step step = plan.on_tick(now_s);
    if (step.run) {
      step_and_publish(now_s, true, step.wheels);
    }
    step_driver.skip_ticks(plan.idle_ticks());
  });
  return 0;
}

}  // namespace coop::ugv
