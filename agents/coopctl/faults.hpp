/// @file
/// Fault injection plans: the scenario's schedule and seeded random campaigns, resolved against
/// the process layout before anything starts (a bad target fails the launch). Pure, no DDS.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scenario.pb.h"
#include "team_plan.hpp"

namespace coop::coopctl {

struct FaultAction {
  double at_s = 0.0;            ///< sim time
  std::string target;           ///< process name
  std::string signal = "KILL";  ///< KILL | TERM | STOP | CONT
  std::optional<double> restart_after_s;
  std::string origin;  ///< "schedule", "campaign" or "request <id>"
};

/// The process a fault target means: a process name ("ugv_2", "localizer"), role:id ("ugv:2"),
/// or a role with exactly one process ("uav"). Throws std::invalid_argument naming the choices.
std::string resolve_target(const std::vector<ProcessSpec>& plan, const std::string& target);

/// SIGKILL / SIGTERM / SIGSTOP / SIGCONT for "KILL" / "TERM" / "STOP" / "CONT" (empty: KILL).
/// Throws std::invalid_argument for anything else.
int signal_number(const std::string& name);

/// The scenario's faults (schedule and campaign), sorted by time, targets resolved. A campaign
/// draws its times, targets and signals from its seed only: the same seed, the same faults.
/// Throws std::invalid_argument naming the fault (faults[i] / campaign) that is wrong.
std::vector<FaultAction> fault_plan(const scenario::Scenario& s,
                                    const std::vector<ProcessSpec>& plan, double duration_s);

}  // namespace coop::coopctl
