// coop_ugv --id I: one UGV's on-board software. Drives the robot's feature point at the
// commanded world velocity v_G,i (coop/ugv/velocity_cmd) by feedback linearization, adds its own
// obstacle-avoidance term v_oa,i from its laser, publishes wheel speeds (or, with
// --ideal-kinematics, v_G,i + v_oa,i on coop/sim/ugv_velocity), its odometry and v_oa,i; stops
// when the command or the encoders go stale.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "coop/dds/agent.hpp"
#include "obstacle_avoidance.hpp"
#include "ugv_node.hpp"

namespace {

/// The value of --id on the command line (for the default agent name), or empty.
std::string id_argument(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--id") == 0 && i + 1 < argc) {
      return argv[i + 1];
    }
    if (std::strncmp(argv[i], "--id=", 5) == 0) {
      return argv[i] + 5;
    }
  }
  return {};
}

std::string policy_list() {
  std::string names;
  for (const std::string& n : coop::ugv::oa_policy_names()) {
    names += (names.empty() ? "" : "|") + n;
  }
  return names;
}

}  // namespace

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner(
      "coop_ugv", "ugv", "UGV driver: feedback-linearized velocity tracking + obstacle avoidance.");
  coop::ugv::UgvAgentOptions options;
  std::string id;
  double x_m = 0.0;
  double y_m = 0.0;
  auto& c = options.config;
  auto& opt = runner.options();
  opt.add("id", "robot id (required); default agent name ugv_<id>", &id);
  opt.add("x", "start feature point x in W, m (from the scenario; logged)", &x_m);
  opt.add("y", "start feature point y in W, m (from the scenario; logged)", &y_m);
  opt.add("heading", "start heading in W, rad (from the scenario)", &c.initial_heading_rad);
  opt.add("oa-policy", "obstacle avoidance: " + policy_list(), &c.oa_policy);
  opt.add_flag("ideal-kinematics",
               "publish v_G + v_oa on coop/sim/ugv_velocity (the simulator's ideal-kinematics "
               "mode) instead of wheel speeds",
               &options.ideal_kinematics);
  opt.add("rate", "control step rate, Hz", &options.rate_hz);
  opt.add("oa-rate",
          "publish v_oa on coop/ugv/oa at most this often, Hz (0: every step; the robot itself "
          "applies v_oa at every step either way)",
          &options.oa_rate_hz);
  opt.add("command-timeout", "a command older than this (when its valid_for_s is 0) is stale, s",
          &c.command_timeout_s);
  opt.add("oa-influence", "rho_0: clearance below which v_oa acts, m", &c.oa.influence_m);
  opt.add("oa-gain", "k_rep, m^3/s", &c.oa.gain_m3_s);
  opt.add("oa-max-speed", "cap of the radial v_oa, m/s", &c.oa.max_speed_m_s);
  const std::string id_text = id_argument(argc, argv);
  if (!id_text.empty()) {
    runner.set_default_name("ugv_" + id_text);
  }
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    if (id.empty()) {
      throw std::invalid_argument("--id I is required");
    }
    std::size_t used = 0;
    unsigned long value = 0;
    try {
      value = std::stoul(id, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != id.size() || id[0] == '-' || value > UINT32_MAX) {
      throw std::invalid_argument("--id: '" + id + "' is not a robot id (0 .. 4294967295)");
    }
    c.robot_id = static_cast<std::uint32_t>(value);
    options.start_m = Eigen::Vector2d(x_m, y_m);
    if (!options.start_m.allFinite()) {
      throw std::invalid_argument("--x and --y must be finite");
    }
    return coop::ugv::run_ugv_agent(ctx, options);
  });
}
