/// @file
/// Small configurations shared by the simulator tests.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "coop/sim/world.hpp"

namespace coop::sim::testing {

/// A world with noise-free sensors, no wind, no UGVs and no obstacles.
inline WorldConfig quiet_config() {
  WorldConfig config;
  config.sensors = config.sensors.without_noise();
  return config;
}

/// Adds a UGV whose axle midpoint is at `axle_m` (the config takes the feature point).
inline void add_ugv_at_axle(WorldConfig& config, std::uint32_t id, const Eigen::Vector2d& axle_m,
                            double heading_rad) {
  UgvConfig ugv;
  ugv.id = id;
  ugv.heading_rad = heading_rad;
  ugv.position_m = axle_m + config.ugv_params.feature_offset_m *
                                Eigen::Vector2d(std::cos(heading_rad), std::sin(heading_rad));
  config.ugvs.push_back(ugv);
}

/// Sends the same wheel command to every UGV, stamped now.
inline void drive_all(World& world, double left_rad_s, double right_rad_s) {
  for (const UgvConfig& ugv : world.config().ugvs) {
    world.set_wheel_command({ugv.id, world.sim_time_s(), left_rad_s, right_rad_s});
  }
}

/// Hover command for the UAV, stamped now.
inline void hold_hover(World& world) {
  RotorCommand command;
  command.stamp_s = world.sim_time_s();
  command.rotor_speed_rad_s.fill(world.uav_model().hover_speed_rad_s());
  world.set_rotor_command(command);
}

}  // namespace coop::sim::testing
