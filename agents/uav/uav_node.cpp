#include "uav_node.hpp"

#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clear_on_exit.hpp"
#include "uav_translate.hpp"

namespace coop::uav {
namespace {

using eprosima::fastdds::dds::SampleInfo;

/// Counts every refused sample on coop/status and logs the first of each (input, reason).
class RejectLog {
 public:
  explicit RejectLog(dds::AgentContext& ctx) : ctx_(ctx) {}
  void note(const char* input, InputResult r) {
    if (r == InputResult::kAccepted) {
      return;
    }
    ctx_.count_rejected();
    std::lock_guard<std::mutex> lock(mutex_);
    if (logged_.insert(std::string(input) + ": " + to_string(r)).second) {
      spdlog::warn("rejected {} sample: {} (further ones are only counted in coop/status)", input,
                   to_string(r));
    }
  }

 private:
  dds::AgentContext& ctx_;
  std::mutex mutex_;
  std::set<std::string> logged_;
};

/// Publishes the agent state for an autopilot output when it changes (the details are string
/// literals, so the comparison is by pointer and nothing is allocated per step).
class StateReporter {
 public:
  explicit StateReporter(dds::AgentContext& ctx) : ctx_(ctx) {}
  void report(const AutopilotOutput& out) {
    switch (out.mode) {
      case AutopilotMode::kWaitingForSensors:
        set(AGENT_STARTING, to_string(out.mode));
        return;
      case AutopilotMode::kTracking:
        if (!out.altimeter_fresh) {
          set(AGENT_DEGRADED, "altimeter stale: no height hold");
        } else {
          set(AGENT_RUNNING, "");
        }
        return;
      case AutopilotMode::kHoverNoCommand:
      case AutopilotMode::kHoverStaleCommand:
        set(AGENT_SAFE, to_string(out.mode));
        return;
      case AutopilotMode::kHoldNoVelocity:
      case AutopilotMode::kOpenLoopNoImu:
        set(AGENT_DEGRADED, to_string(out.mode));
        return;
    }
  }
  void set(AgentState state, const char* detail) {
    if (state != state_ || detail != detail_) {
      state_ = state;
      detail_ = detail;
      ctx_.set_state(state, detail);
    }
  }

 private:
  dds::AgentContext& ctx_;
  AgentState state_ = AGENT_STOPPING;
  const char* detail_ = nullptr;
};

int run_dynamic(dds::AgentContext& ctx, const UavAgentOptions& options) {
  std::mutex mutex;
  Autopilot autopilot(options.config);  // refuses a bad parameter, naming it
  RejectLog rejects(ctx);
  coop::Origin command_origin;
  dds::StepDriver driver(ctx, options.rate_hz);
  dds::Writer<coop::RotorSpeedCommand> writer(ctx.participant(), dds::topics::kRotorCmd);
  driver.output(writer);

  auto& p = ctx.participant();
  dds::Reader<coop::Imu> imu(p, dds::topics::kImu, [&](const coop::Imu& m, const SampleInfo&) {
    std::lock_guard<std::mutex> lock(mutex);
    rejects.note("IMU", autopilot.set_imu(from_idl(m)));
  });
  dds::Reader<coop::VelocitySensor> velocity(
      p, dds::topics::kVelocitySensor, [&](const coop::VelocitySensor& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        rejects.note("velocity sensor", autopilot.set_velocity(from_idl(m)));
      });
  dds::Reader<coop::Altimeter> altimeter(
      p, dds::topics::kAltimeter, [&](const coop::Altimeter& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        rejects.note("altimeter", autopilot.set_altimeter(from_idl(m)));
      });
  // Realtime: set before the loop starts; a step on each accepted command, on the reader's
  // thread (under `mutex`), so the rotors act on it now rather than at the next loop tick.
  std::function<void()> on_command;
  dds::Reader<coop::UavVelocityCommand> command(
      p, dds::topics::kUavVelocityCmd, [&](const coop::UavVelocityCommand& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        const InputResult r = autopilot.set_command(from_idl(m));
        if (r == InputResult::kAccepted) {
          command_origin = m.header().origin();
        }
        rejects.note("velocity command", r);
        if (r == InputResult::kAccepted && on_command) {
          on_command();
        }
      });
  driver.input(imu);
  driver.input(velocity);
  driver.input(altimeter);
  driver.input(command);
  spdlog::info(
      "autopilot: {} Hz, tilt <= {:.1f} deg, |v_xy| <= {} m/s, |v_z| <= {} m/s; "
      "command stale after {} s (or its valid_for_s): hover",
      options.rate_hz, options.config.limits.max_tilt_rad * 180.0 / 3.14159265358979323846,
      options.config.limits.max_horizontal_speed_m_s, options.config.limits.max_vertical_speed_m_s,
      options.config.timeouts.command_s);

  coop::RotorSpeedCommand msg;
  std::uint64_t stale_seen = 0;
  StateReporter state(ctx);
  const auto step_and_publish = [&](double now_s, bool reactive) {  // under `mutex`
    const AutopilotOutput& out = autopilot.step(now_s);
    ctx.count_stale(autopilot.stale_events() - stale_seen);
    stale_seen = autopilot.stale_events();
    if (out.valid) {
      to_idl(out.rotor_speed_rad_s, now_s, msg);
      // The command derives from the velocity command (and through it from the camera frame).
      msg.header().origin(out.command_fresh ? command_origin : coop::Origin{});
      writer.write(msg);
    }
    if (!reactive) {
      state.report(out);
    }
  };
  runtime::ClearOnExit clear_on_exit{mutex, on_command};
  if (!ctx.lockstep()) {  // in lockstep the StepDriver protocol alone decides when to step
    std::lock_guard<std::mutex> lock(mutex);
    on_command = [&] { step_and_publish(driver.sim_time_s(), true); };
  }
  driver.run([&](double now_s) {
    std::lock_guard<std::mutex> lock(mutex);
    step_and_publish(now_s, false);
  });
  return 0;
}

int run_ideal(dds::AgentContext& ctx, const UavAgentOptions& options) {
  validate(options.config);
  std::mutex mutex;
  const AutopilotConfig& c = options.config;
  CommandGate gate(c.limits, c.timeouts, c.bounds);
  RejectLog rejects(ctx);
  coop::Origin command_origin;
  dds::StepDriver driver(ctx, options.rate_hz);
  dds::Writer<coop::UavVelocityCommand> writer(ctx.participant(), dds::topics::kUavActuation);
  driver.output(writer);
  std::function<void()> on_command;  // realtime: forward each accepted command at once
  dds::Reader<coop::UavVelocityCommand> command(
      ctx.participant(), dds::topics::kUavVelocityCmd,
      [&](const coop::UavVelocityCommand& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        const InputResult r = gate.set(from_idl(m));
        if (r == InputResult::kAccepted) {
          command_origin = m.header().origin();
        }
        rejects.note("velocity command", r);
        if (r == InputResult::kAccepted && on_command) {
          on_command();
        }
      });
  driver.input(command);
  spdlog::info("ideal kinematics: forwarding v_A to {} at {} Hz (zero when stale)",
               dds::topics::kUavActuation.info.name, options.rate_hz);

  coop::UavVelocityCommand msg;
  std::uint64_t stale_seen = 0;
  StateReporter state(ctx);
  const auto forward = [&](double now_s) {  // under `mutex`
    const bool fresh = gate.update(now_s);
    ctx.count_stale(gate.stale_events() - stale_seen);
    stale_seen = gate.stale_events();
    if (fresh) {
      to_idl(gate.clamped_velocity_m_s(), gate.clamped_yaw_rate_rad_s(), now_s, msg);
      msg.header().origin(command_origin);
      state.set(AGENT_RUNNING, "ideal kinematics: forwarding v_A");
    } else {
      to_idl(Eigen::Vector3d::Zero(), 0.0, now_s, msg);
      msg.header().origin(coop::Origin{});
      state.set(AGENT_SAFE, gate.has_command() ? to_string(AutopilotMode::kHoverStaleCommand)
                                               : to_string(AutopilotMode::kHoverNoCommand));
    }
    writer.write(msg);
  };
  runtime::ClearOnExit clear_on_exit{mutex, on_command};
  if (!ctx.lockstep()) {  // in lockstep the StepDriver protocol alone decides when to forward
    std::lock_guard<std::mutex> lock(mutex);
    on_command = [&] { forward(driver.sim_time_s()); };
  }
  driver.run([&](double now_s) {
    std::lock_guard<std::mutex> lock(mutex);
    forward(now_s);
  });
  return 0;
}

}  // namespace

int run_uav_agent(dds::AgentContext& ctx, const UavAgentOptions& options) {
  return options.ideal_kinematics ? run_ideal(ctx, options) : run_dynamic(ctx, options);
}

}  // namespace coop::uav
