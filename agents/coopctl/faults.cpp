#include "faults.hpp"

#include <signal.h>

#include <algorithm>
#include <random>
#include <stdexcept>

namespace coop::coopctl {

std::string resolve_target(const std::vector<ProcessSpec>& plan, const std::string& target) {
  std::string choices;
  for (const auto& p : plan) {
    if (p.name == target) {
      return p.name;
    }
    choices += (choices.empty() ? "" : ", ") + p.name;
  }
  const auto colon = target.find(':');
  if (colon != std::string::npos) {
    const std::string name = target.substr(0, colon) + "_" + target.substr(colon + 1);
    for (const auto& p : plan) {
      if (p.name == name) {
        return p.name;
      }
    }
  } else {
    std::vector<std::string> of_role;
    for (const auto& p : plan) {
      if (p.role == target) {
        of_role.push_back(p.name);
      }
    }
    if (of_role.size() == 1) {
      return of_role.front();
    }
    if (of_role.size() > 1) {
      throw std::invalid_argument("'" + target + "' has " + std::to_string(of_role.size()) +
                                  " processes; name one (" + target + ":ID or its name)");
    }
  }
  throw std::invalid_argument("no process '" + target + "' in this team (processes: " + choices +
                              ")");
}

int signal_number(const std::string& name) {
  if (name.empty() || name == "KILL") return SIGKILL;
  if (name == "TERM") return SIGTERM;
  if (name == "STOP") return SIGSTOP;
  if (name == "CONT") return SIGCONT;
  throw std::invalid_argument("signal '" + name + "' is not KILL, TERM, STOP or CONT");
}

std::vector<FaultAction> fault_plan(const scenario::Scenario& s,
                                    const std::vector<ProcessSpec>& plan, double duration_s) {
  std::vector<FaultAction> out;
  for (int i = 0; i < s.faults_size(); ++i) {
    const auto& f = s.faults(i);
    FaultAction a;
    a.at_s = f.at_s();
    try {
      a.target = resolve_target(plan, f.target());
      signal_number(f.signal());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("faults[" + std::to_string(i) + "]: " + e.what());
    }
    if (a.target == "sim") {
      throw std::invalid_argument("faults[" + std::to_string(i) +
                                  "]: the simulator is the run itself; stop the run instead");
    }
    a.signal = f.signal().empty() ? "KILL" : f.signal();
    if (f.has_restart_after_s()) a.restart_after_s = f.restart_after_s();
    a.origin = "schedule";
    out.push_back(a);
  }
  if (s.has_campaign() && s.campaign().events() > 0) {
    const auto& c = s.campaign();
    std::vector<std::string> targets;
    try {
      for (const auto& t : c.targets()) targets.push_back(resolve_target(plan, t));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("campaign.targets: ") + e.what());
    }
    if (targets.empty()) {
      for (const auto& p : plan) {
        if (p.role == "ugv" || p.role == "localizer" || p.role == "uav" || p.role == "controller") {
          targets.push_back(p.name);
        }
      }
    }
    std::vector<std::string> signals(c.signals().begin(), c.signals().end());
    if (signals.empty()) signals.push_back("KILL");
    const double start = c.start_s() > 0.0 ? c.start_s() : 5.0;
    const double end = c.end_s() > 0.0 ? c.end_s() : std::max(start + 1.0, duration_s - 10.0);
    if (!(end > start)) {
      throw std::invalid_argument("campaign: end_s must be after start_s (and within the run)");
    }
    const double spacing =
        c.min_spacing_s() > 0.0 ? c.min_spacing_s() : 0.5 * (end - start) / c.events();
    if (spacing * (c.events() - 1) > end - start) {
      throw std::invalid_argument("campaign: " + std::to_string(c.events()) +
                                  " events do not fit min_spacing_s apart in [start_s, end_s]");
    }
    // Times: sorted uniform draws over the slack, then spread by the spacing (so every gap is
    // at least min_spacing_s and the set depends on the seed only).
    std::mt19937_64 rng(c.seed());
    std::uniform_real_distribution<double> u(0.0, (end - start) - spacing * (c.events() - 1));
    std::vector<double> slack(c.events());
    for (double& x : slack) x = u(rng);
    std::sort(slack.begin(), slack.end());
    for (std::uint32_t k = 0; k < c.events(); ++k) {
      FaultAction a;
      a.at_s = start + slack[k] + spacing * k;
      a.target = targets[std::uniform_int_distribution<std::size_t>(0, targets.size() - 1)(rng)];
      a.signal = signals[std::uniform_int_distribution<std::size_t>(0, signals.size() - 1)(rng)];
      a.restart_after_s = c.restart_after_s() > 0.0 ? c.restart_after_s() : 2.0;
      a.origin = "campaign";
      out.push_back(a);
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const FaultAction& a, const FaultAction& b) { return a.at_s < b.at_s; });
  return out;
}

}  // namespace coop::coopctl
