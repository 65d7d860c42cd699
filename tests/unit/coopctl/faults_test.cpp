// Fault plans: targets resolved against the layout, schedules sorted, campaigns seeded.
#include "faults.hpp"

#include <signal.h>

#include <set>

#include <gtest/gtest.h>

namespace coop::coopctl {
namespace {

std::vector<ProcessSpec> team() {
  std::vector<ProcessSpec> plan;
  for (const auto& [name, role] :
       std::vector<std::pair<std::string, std::string>>{{"recorder", "recorder"},
                                                        {"localizer", "localizer"},
                                                        {"controller", "controller"},
                                                        {"uav", "uav"},
                                                        {"ugv_1", "ugv"},
                                                        {"ugv_2", "ugv"},
                                                        {"sim", "sim"}}) {
    plan.push_back({name, role, {"/bin/true"}, true});
  }
  return plan;
}

TEST(FaultTargets, NamesRoleIdAndSingleProcessRoles) {
  const auto plan = team();
  EXPECT_EQ(resolve_target(plan, "ugv_2"), "ugv_2");
  EXPECT_EQ(resolve_target(plan, "ugv:1"), "ugv_1");
  EXPECT_EQ(resolve_target(plan, "uav"), "uav");
  try {
    resolve_target(plan, "ugv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has 2 processes"), std::string::npos) << e.what();
  }
  try {
    resolve_target(plan, "ugv:9");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ugv_1, ugv_2"), std::string::npos) << e.what();
  }
}

TEST(FaultTargets, Signals) {
  EXPECT_EQ(signal_number(""), SIGKILL);
  EXPECT_EQ(signal_number("TERM"), SIGTERM);
  EXPECT_EQ(signal_number("STOP"), SIGSTOP);
  EXPECT_EQ(signal_number("CONT"), SIGCONT);
  EXPECT_THROW(signal_number("kill"), std::invalid_argument);
}

TEST(FaultPlan, ScheduleIsSortedAndResolved) {
  scenario::Scenario s;
  auto* a = s.add_faults();
  a->set_at_s(12);
  a->set_target("localizer");
  auto* b = s.add_faults();
  b->set_at_s(5);
  b->set_target("ugv:2");
  b->set_signal("STOP");
  b->set_restart_after_s(1.5);
  const auto plan = fault_plan(s, team(), 30.0);
  ASSERT_EQ(plan.size(), 2u);
  EXPECT_EQ(plan[0].target, "ugv_2");
  EXPECT_EQ(plan[0].signal, "STOP");
  EXPECT_EQ(plan[0].restart_after_s.value_or(-1), 1.5);
  EXPECT_EQ(plan[1].target, "localizer");
  EXPECT_EQ(plan[1].signal, "KILL");
  EXPECT_FALSE(plan[1].restart_after_s.has_value()) << "the role's own policy";
}

TEST(FaultPlan, BadTargetNamesTheFault) {
  scenario::Scenario s;
  s.add_faults()->set_target("ugv:1");
  s.add_faults()->set_target("gripper");
  try {
    fault_plan(s, team(), 30.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("faults[1]: no process 'gripper'"), std::string::npos)
        << e.what();
  }
  scenario::Scenario t;
  t.add_faults()->set_target("sim");
  EXPECT_THROW(fault_plan(t, team(), 30.0), std::invalid_argument);
}

TEST(FaultPlan, CampaignIsSeededSpacedAndWithinTheWindow) {
  scenario::Scenario s;
  auto* c = s.mutable_campaign();
  c->set_events(20);
  c->set_seed(7);
  c->set_start_s(5);
  c->set_end_s(205);
  c->set_min_spacing_s(6);
  c->set_restart_after_s(2);
  const auto a = fault_plan(s, team(), 215.0);
  const auto b = fault_plan(s, team(), 215.0);
  ASSERT_EQ(a.size(), 20u);
  std::set<std::string> targets;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].at_s, b[k].at_s) << "same seed, same campaign";
    EXPECT_EQ(a[k].target, b[k].target);
    EXPECT_GE(a[k].at_s, 5.0);
    EXPECT_LE(a[k].at_s, 205.0);
    if (k > 0) {
      EXPECT_GE(a[k].at_s - a[k - 1].at_s, 6.0 - 1e-9);
    }
    EXPECT_NE(a[k].target, "sim");
    EXPECT_NE(a[k].target, "recorder");
    EXPECT_EQ(a[k].restart_after_s.value_or(-1), 2.0);
    targets.insert(a[k].target);
  }
  EXPECT_GE(targets.size(), 3u) << "the draws spread over the default targets";
  c->set_seed(8);
  const auto other = fault_plan(s, team(), 215.0);
  EXPECT_NE(other[0].at_s, a[0].at_s) << "another seed, another campaign";
  c->set_min_spacing_s(20);  // 19 gaps of 20 s do not fit in 200 s
  EXPECT_THROW(fault_plan(s, team(), 215.0), std::invalid_argument);
}

}  // namespace
}  // namespace coop::coopctl
