/// @file
/// The coop_uav process body: wires the Autopilot (or, in ideal-kinematics mode, the command
/// gate alone) to its topics and runs it on the simulator's clock through a StepDriver.
#pragma once

#include "autopilot.hpp"
#include "coop/dds/agent.hpp"

namespace coop::uav {

struct UavAgentOptions {
  AutopilotConfig config;
  double rate_hz = 250.0;         ///< control step rate (sim time in lockstep)
  bool ideal_kinematics = false;  ///< forward v_A to coop/sim/uav_velocity instead of flying
};

/// Runs until a stop is requested; returns the exit code.
int run_uav_agent(dds::AgentContext& ctx, const UavAgentOptions& options);

}  // namespace coop::uav
