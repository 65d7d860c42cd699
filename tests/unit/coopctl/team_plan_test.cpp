#include "team_plan.hpp"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

namespace coop::coopctl {
namespace {

scenario::Scenario team(int n, bool lockstep) {
  std::string text = "name: \"t\"\n";
  for (int i = 1; i <= n; ++i) {
    text += "ugvs { id: " + std::to_string(i) + " position_m { x: " + std::to_string(i) + " } }\n";
  }
  text += lockstep ? "time_mode: LOCKSTEP\n" : "";
  return scenario::parse_scenario(text, "t.txtpb");
}

LaunchOptions options() {
  LaunchOptions o;
  o.bin_dir = "/b";
  o.scenario_path = "/s.txtpb";
  return o;
}

bool has(const ProcessSpec& p, const std::string& a, const std::string& b) {
  for (std::size_t i = 0; i + 1 < p.argv.size(); ++i) {
    if (p.argv[i] == a && p.argv[i + 1] == b) return true;
  }
  return false;
}

TEST(TeamPlan, EveryRoleOnceAndOneUgvAgentPerRobot) {
  const auto plan = plan_team(team(3, false), options());
  std::vector<std::string> names;
  for (const auto& p : plan) names.push_back(p.name);
  for (const char* n : {"sim", "uav", "localizer", "weighting", "controller", "mission", "ugv_1",
                        "ugv_2", "ugv_3"}) {
    EXPECT_EQ(std::count(names.begin(), names.end(), n), 1) << n;
  }
  EXPECT_EQ(plan.back().name, "sim") << "the simulator starts last";
  for (const auto& p : plan) {
    EXPECT_TRUE(has(p, "--time-mode", "realtime")) << p.name;
    EXPECT_NE(std::find(p.argv.begin(), p.argv.end(), "--exit-with-parent"), p.argv.end());
  }
}

TEST(TeamPlan, TheScenariosVoaRateGoesToEveryUgvAgentAndOnlyWhenSet) {
  scenario::Scenario s = team(2, false);
  for (const auto& p : plan_team(s, options())) {
    EXPECT_EQ(std::find(p.argv.begin(), p.argv.end(), "--oa-rate"), p.argv.end()) << p.name;
  }
  s.mutable_rates()->set_oa_hz(30.0);
  int ugvs = 0;
  for (const auto& p : plan_team(s, options())) {
    if (p.role == "ugv") {
      ++ugvs;
      EXPECT_TRUE(has(p, "--oa-rate", "30")) << p.name;
    } else {
      EXPECT_EQ(std::find(p.argv.begin(), p.argv.end(), "--oa-rate"), p.argv.end()) << p.name;
    }
  }
  EXPECT_EQ(ugvs, 2);
}

TEST(TeamPlan, LockstepWiresTheChainAndTheSimulatorWaitsForEveryAgent) {
  const auto plan = plan_team(team(2, true), options());
  for (const auto& p : plan) {
    if (p.role == "ugv" || p.role == "uav") {
      EXPECT_TRUE(has(p, "--lockstep-after", "controller"));
    }
    if (p.role == "controller") {
      EXPECT_TRUE(has(p, "--lockstep-after", "localizer"));
    }
    if (p.role == "sim") {
      EXPECT_TRUE(has(p, "--lockstep-agents", "localizer,controller,weighting,uav,ugv_1,ugv_2"));
    }
  }
}

TEST(TeamPlan, TimeModeOverrideWins) {
  LaunchOptions o = options();
  o.time_mode = "realtime";
  EXPECT_EQ(effective_time_mode(team(2, true), o), "realtime");
  o.time_mode = "fast";
  EXPECT_THROW(plan_team(team(2, true), o), std::invalid_argument);
}

TEST(TeamPlan, HotStandbyControllersAndTheStrongestLeadsTheLockstepChain) {
  scenario::Scenario s = team(2, true);
  auto* a = s.add_controllers();
  a->set_name("ctrl_a");
  a->set_ownership_strength(10);
  auto* b = s.add_controllers();
  b->set_name("ctrl_b");
  b->set_ownership_strength(20);
  const auto plan = plan_team(s, options());
  int controllers = 0;
  for (const auto& p : plan) {
    if (p.role == "controller") ++controllers;
    if (p.role == "ugv") {
      EXPECT_TRUE(has(p, "--lockstep-after", "ctrl_b"));
    }
  }
  EXPECT_EQ(controllers, 2);
  b->set_name("ctrl_a");
  EXPECT_THROW(plan_team(s, options()), std::invalid_argument);
}

TEST(TeamPlan, SchedulingGivesTheFirstMatchingPriorityAndRefusesAnUnusedEntry) {
  scenario::Scenario s = team(2, false);
  auto* a = s.add_scheduling();
  a->set_process("ugv_2");
  a->set_fifo_priority(0);  // exempted before the glob below
  auto* b = s.add_scheduling();
  b->set_process("ugv_*");
  b->set_fifo_priority(20);
  auto* c = s.add_scheduling();
  c->set_process("localizer");
  c->set_fifo_priority(30);
  for (const auto& p : plan_team(s, options())) {
    const auto it = std::find(p.argv.begin(), p.argv.end(), "--rt-priority");
    if (p.name == "ugv_1") {
      EXPECT_TRUE(has(p, "--rt-priority", "20"));
    } else if (p.name == "localizer") {
      EXPECT_TRUE(has(p, "--rt-priority", "30"));
    } else {
      EXPECT_EQ(it, p.argv.end()) << p.name;
    }
  }
  auto* typo = s.add_scheduling();
  typo->set_process("localiser");
  typo->set_fifo_priority(30);
  try {
    plan_team(s, options());
    ADD_FAILURE() << "an entry matching no process was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scheduling[3]: 'localiser' matches no process"),
              std::string::npos)
        << e.what();
  }
}

// The check coopctl launch (local processes) and coopctl host (its own) make before starting a
// process whose scheduling { } asks for SCHED_FIFO: the planned priority reaches the probe, and a
// refusal names the priority and the probe's reason.
TEST(TeamPlan, RtPriorityRefusalAsksTheProbeForThePlannedPriority) {
  scenario::Scenario s = team(1, false);
  auto* e = s.add_scheduling();
  e->set_process("ugv_1");
  e->set_fifo_priority(20);
  std::vector<int> asked;
  const auto refuse = [&](int priority) {
    asked.push_back(priority);
    return std::string("needs CAP_SYS_NICE");
  };
  const auto allow = [&](int priority) {
    asked.push_back(priority);
    return std::string();
  };
  for (const auto& p : plan_team(s, options())) {
    if (p.name == "ugv_1") {
      EXPECT_EQ(rt_priority_refusal(p.argv, refuse),
                "--rt-priority 20, which this user may not set here: needs CAP_SYS_NICE");
      EXPECT_EQ(rt_priority_refusal(p.argv, allow), "");
    } else {
      EXPECT_EQ(rt_priority_refusal(p.argv, refuse), "") << p.name << " asks for no priority";
    }
  }
  EXPECT_EQ(asked, (std::vector<int>{20, 20})) << "only ugv_1 was probed, at its priority";
  EXPECT_EQ(rt_priority_refusal({"coop_ugv", "--rt-priority"}, allow),
            "--rt-priority without a value");
  EXPECT_EQ(rt_priority_refusal({"coop_ugv", "--rt-priority", "2x"}, allow),
            "--rt-priority '2x' is not an integer");
  EXPECT_EQ(asked.size(), 2U) << "a malformed value never reaches the probe";
}

TEST(TeamPlan, SchedulingCpusReachTheMatchedProcessesAndTheirRefusalNamesThem) {
  scenario::Scenario s = team(2, false);
  auto* chain = s.add_scheduling();
  chain->set_process("localizer");
  chain->set_fifo_priority(20);
  chain->set_cpus("1");
  auto* ugvs = s.add_scheduling();
  ugvs->set_process("ugv_*");
  ugvs->set_cpus("0-1");  // CPUs without a priority
  std::vector<std::string> asked;
  const auto only_cpu_0_and_1 = [&](const std::string& cpus) {
    asked.push_back(cpus);
    return cpus == "1" || cpus == "0-1" ? std::string() : std::string("CPU 5 is not one");
  };
  const auto no_priority_check = [](int) { return std::string(); };
  for (const auto& p : plan_team(s, options())) {
    if (p.name == "localizer") {
      EXPECT_TRUE(has(p, "--rt-priority", "20"));
      EXPECT_TRUE(has(p, "--cpus", "1"));
    } else if (p.name == "ugv_1" || p.name == "ugv_2") {
      EXPECT_TRUE(has(p, "--cpus", "0-1")) << p.name;
      EXPECT_EQ(std::find(p.argv.begin(), p.argv.end(), "--rt-priority"), p.argv.end());
    } else {
      EXPECT_EQ(std::find(p.argv.begin(), p.argv.end(), "--cpus"), p.argv.end()) << p.name;
    }
    EXPECT_EQ(scheduling_refusal(p.argv, no_priority_check, only_cpu_0_and_1), "") << p.name;
  }
  EXPECT_EQ(asked, (std::vector<std::string>{"1", "0-1", "0-1"}));
  EXPECT_EQ(cpus_refusal({"coop_sim", "--cpus", "5"}, only_cpu_0_and_1),
            "--cpus 5, which this process may not use here: CPU 5 is not one");
  EXPECT_EQ(cpus_refusal({"coop_sim", "--cpus"}, only_cpu_0_and_1), "--cpus without a value");
  // The priority is checked first; its refusal is the one named.
  const auto refuse_priority = [](int) { return std::string("needs CAP_SYS_NICE"); };
  EXPECT_EQ(scheduling_refusal({"coop_sim", "--rt-priority", "20", "--cpus", "5"}, refuse_priority,
                               only_cpu_0_and_1),
            "--rt-priority 20, which this user may not set here: needs CAP_SYS_NICE");
  EXPECT_EQ(scheduling_refusal({"coop_sim", "--rt-priority", "20", "--cpus", "5"},
                               no_priority_check, only_cpu_0_and_1),
            "--cpus 5, which this process may not use here: CPU 5 is not one");
}

// Every shipped scenario parses and plans (a scheduling or placement entry matching no process
// would be refused here); low_latency puts exactly the chain under SCHED_FIFO.
TEST(TeamPlan, EveryShippedScenarioPlansAndLowLatencySchedulesTheChain) {
  int scenarios = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(COOP_SOURCE_DIR) +
                                                               "/launch_scripts/scenarios")) {
    if (entry.path().extension() != ".txtpb") continue;
    SCOPED_TRACE(entry.path().string());
    const scenario::Scenario s = scenario::load_scenario_file(entry.path().string());
    LaunchOptions o = options();
    o.recording_path = "/r.mcap";
    const auto plan = plan_team(s, o);
    EXPECT_FALSE(plan.empty());
    ++scenarios;
    if (entry.path().stem() != "low_latency") continue;
    for (const auto& p : plan) {
      const bool chain = p.role == "sim" || p.role == "localizer" || p.role == "controller" ||
                         p.role == "ugv" || p.role == "uav";
      EXPECT_EQ(has(p, "--rt-priority", "20"), chain) << p.name;
      // The simulator, the localizer and the controller share a CPU with the recorder, which
      // reads their every sample; the UGV agents take either CPU.
      const bool first_hops = p.role == "sim" || p.role == "localizer" || p.role == "controller" ||
                              p.role == "recorder";
      if (p.role == "ugv") {
        EXPECT_EQ(std::find(p.argv.begin(), p.argv.end(), "--cpus"), p.argv.end()) << p.name;
      } else {
        EXPECT_TRUE(has(p, "--cpus", first_hops ? "1" : "0")) << p.name;
      }
    }
  }
  EXPECT_GE(scenarios, 8);
}

TEST(TeamPlan, NoUgvsIsRefused) {
  EXPECT_THROW(plan_team(scenario::parse_scenario("name: \"e\"\n", "e"), options()),
               std::invalid_argument);
}

}  // namespace
}  // namespace coop::coopctl
