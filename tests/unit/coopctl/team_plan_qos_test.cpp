// The scenario's qos { } in the team plan: every process gets the same --qos, the transport
// chooses the participant profile, and best-effort streams are refused in lockstep.
#include <algorithm>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "team_plan.hpp"

namespace coop::coopctl {
namespace {

scenario::Scenario team(const std::string& extra) {
  return scenario::parse_scenario(
      "name: \"t\"\nugvs { id: 1 position_m { x: 1 } }\nugvs { id: 2 position_m { x: 2 } }\n" +
          extra,
      "t.txtpb");
}

LaunchOptions options() {
  LaunchOptions o;
  o.bin_dir = "/b";
  o.scenario_path = "/s.txtpb";
  o.recording_path = "/r.mcap";
  return o;
}

std::string value_of(const ProcessSpec& p, const std::string& option) {
  const auto it = std::find(p.argv.begin(), p.argv.end(), option);
  return it != p.argv.end() && it + 1 != p.argv.end() ? *(it + 1) : "";
}

TEST(TeamPlanQos, EveryProcessGetsTheSameQos) {
  const auto plan =
      plan_team(team("qos { reliability: RELIABLE depth: 8 lease_ms: 500 }\n"), options());
  ASSERT_GT(plan.size(), 8u);
  for (const auto& p : plan) {
    EXPECT_EQ(value_of(p, "--qos"), "reliability=reliable,depth=8,lease_ms=500") << p.name;
  }
}

TEST(TeamPlanQos, NoQosNoOption) {
  for (const auto& p : plan_team(team(""), options())) {
    EXPECT_EQ(std::count(p.argv.begin(), p.argv.end(), "--qos"), 0) << p.name;
  }
}

TEST(TeamPlanQos, TransportChoosesTheProfileOfEveryProcess) {
  const auto s = team("qos { transport: UDP }\n");
  EXPECT_EQ(team_profile(s, options()), "coop_udp_local");
  for (const auto& p : plan_team(s, options())) {
    EXPECT_EQ(value_of(p, "--profile"), "coop_udp_local") << p.name;
    EXPECT_EQ(value_of(p, "--qos"), "transport=udp") << p.name;
  }
  LaunchOptions o = options();
  o.profile = "coop_shm_only";
  EXPECT_THROW(plan_team(s, o), std::invalid_argument);
  o.profile = "coop_udp_local";
  EXPECT_NO_THROW(plan_team(s, o));
}

TEST(TeamPlanQos, BestEffortStreamsAreRefusedInLockstep) {
  LaunchOptions o = options();
  o.time_mode = "lockstep";
  try {
    plan_team(team("qos { reliability: BEST_EFFORT }\n"), o);
    FAIL() << "best effort accepted in lockstep";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lockstep"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(plan_team(team("qos { preset: \"reliable_streams\" }\n"), o));
  o.time_mode = "realtime";
  EXPECT_NO_THROW(plan_team(team("qos { reliability: BEST_EFFORT }\n"), o));
}

}  // namespace
}  // namespace coop::coopctl
