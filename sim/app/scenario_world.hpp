/// @file
/// Scenario (idl/scenario.proto) -> simulator configuration. No DDS.
#pragma once

#include "coop/scenario/scenario.hpp"
#include "coop/sim/world_config.hpp"

namespace coop::sim {

/// Builds the world configuration: robots, obstacles, wind, sensor rates and noise (unset
/// scenario fields keep the simulator's defaults; ideal_sensors zeroes every noise source).
/// The result still goes through World's own validation (overlaps, limits).
WorldConfig world_config_from(const scenario::Scenario& s);

/// Simulator tick rate (clock publication and lockstep granularity), Hz.
double tick_rate_hz(const scenario::Scenario& s);

}  // namespace coop::sim
