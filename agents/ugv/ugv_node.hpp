/// @file
/// The coop_ugv process body: wires one robot's Driver to its topics and runs it on the
/// simulator's clock through a StepDriver.
#pragma once

#include "coop/dds/agent.hpp"
#include "driver.hpp"

namespace coop::ugv {

struct UgvAgentOptions {
  DriverConfig config;
  double rate_hz = 100.0;         ///< control step rate (sim time in lockstep)
  double oa_rate_hz = 0.0;        ///< coop/ugv/oa publication rate (0: every step)
  bool ideal_kinematics = false;  ///< publish v_G + v_oa on coop/sim/ugv_velocity, not wheels
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();  ///< start feature point, W (logged only)
};

/// Runs until a stop is requested; returns the exit code.
int run_ugv_agent(dds::AgentContext& ctx, const UgvAgentOptions& options);

}  // namespace coop::ugv
