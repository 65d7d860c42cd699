// coop_sim: the world simulator process. Loads a scenario, builds coop::sim::World and runs it
// paced by the wall clock or in lockstep with the agents (see sim/README.md).
#include <sstream>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/scenario/scenario.hpp"
#include "scenario_world.hpp"
#include "sim_node.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_sim", "sim",
                                "World simulator: quadrotor, differential-drive UGVs, obstacles, "
                                "sensors; realtime or lockstep.");
  std::string scenario_path;
  double duration_s = -1.0;
  double realtime_factor = 1.0;
  std::string lockstep_agents;
  double start_timeout_s = 60.0;
  unsigned seed = 0;
  runner.options().add("scenario", "scenario file (protobuf text format), required",
                       &scenario_path);
  runner.options().add("duration",
                       "stop after this sim time, s (default: the scenario's; 0 = "
                       "until stopped)",
                       &duration_s);
  runner.options().add("realtime-factor", "realtime mode: sim seconds per wall second",
                       &realtime_factor);
  runner.options().add("lockstep-agents", "lockstep: comma-separated agents to wait for",
                       &lockstep_agents);
  runner.options().add("lockstep-start-timeout", "lockstep: wait for every agent at start, s",
                       &start_timeout_s);
  runner.options().add("seed", "override the scenario's seed (0 = keep)", &seed);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    if (scenario_path.empty()) {
      throw std::invalid_argument("--scenario FILE is required");
    }
    coop::scenario::Scenario scenario = coop::scenario::load_scenario_file(scenario_path);
    if (seed != 0) {
      scenario.set_seed(seed);
    }
    const coop::sim::WorldConfig config = coop::sim::world_config_from(scenario);
    coop::sim::SimNodeOptions options;
    options.tick_hz = coop::sim::tick_rate_hz(scenario);
    options.clock_hz = scenario.rates().has_clock_hz() ? scenario.rates().clock_hz() : 0.0;
    options.duration_s = duration_s >= 0.0 ? duration_s : scenario.duration_s();
    options.realtime_factor = realtime_factor;
    options.lockstep_start_timeout_s = start_timeout_s;
    std::stringstream agents(lockstep_agents);
    for (std::string a; std::getline(agents, a, ',');) {
      if (!a.empty()) {
        options.lockstep_agents.push_back(a);
      }
    }
    spdlog::info("scenario '{}' from {}", scenario.name(), scenario_path);
    coop::sim::SimNode node(ctx, config, options);
    return node.run();
  });
}
