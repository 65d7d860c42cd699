// coop_uav: the UAV's on-board software. Flies the quadrotor at the commanded world velocity v_A
// (coop/uav/velocity_cmd) by the cascaded autopilot of autopilot.hpp, from its IMU, velocity
// sensor and altimeter, publishing rotor speeds on coop/uav/rotor_cmd; hovers when the command
// goes stale. With --ideal-kinematics it forwards v_A to coop/sim/uav_velocity instead.
#include <cmath>
#include <stdexcept>

#include "coop/dds/agent.hpp"
#include "uav_node.hpp"

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_uav", "uav",
                                "UAV autopilot: tracks the commanded world velocity v_A.");
  coop::uav::UavAgentOptions options;
  double rate_hz = 0.0;
  double max_tilt_deg = options.config.limits.max_tilt_rad * 180.0 / kPi;
  auto& limits = options.config.limits;
  auto& opt = runner.options();
  opt.add_flag("ideal-kinematics",
               "forward the validated v_A to coop/sim/uav_velocity (the simulator's "
               "ideal-kinematics mode) instead of flying",
               &options.ideal_kinematics);
  opt.add("rate", "control step rate, Hz (default 250; 100 with --ideal-kinematics)", &rate_hz);
  opt.add("command-timeout", "a command older than this (when its valid_for_s is 0) is stale, s",
          &options.config.timeouts.command_s);
  opt.add("max-tilt-deg", "tilt limit, deg", &max_tilt_deg);
  opt.add("max-horizontal-speed", "command clamp, m/s", &limits.max_horizontal_speed_m_s);
  opt.add("max-vertical-speed", "command clamp, m/s", &limits.max_vertical_speed_m_s);
  opt.add("max-yaw-rate", "command clamp, rad/s", &limits.max_yaw_rate_rad_s);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    options.rate_hz = rate_hz > 0.0 ? rate_hz : (options.ideal_kinematics ? 100.0 : 250.0);
    if (!std::isfinite(max_tilt_deg)) {
      throw std::invalid_argument("--max-tilt-deg must be finite");
    }
    limits.max_tilt_rad = max_tilt_deg * kPi / 180.0;
    return coop::uav::run_uav_agent(ctx, options);
  });
}
