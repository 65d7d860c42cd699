#include "team_plan.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace coop::coopctl {
namespace {

/// Shortest text that reads back as exactly `v`.
std::string fmt(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

}  // namespace

std::string effective_time_mode(const scenario::Scenario& s, const LaunchOptions& o) {
  if (!o.time_mode.empty()) {
    return o.time_mode;
  }
  return s.time_mode() == scenario::LOCKSTEP ? "lockstep" : "realtime";
}

std::string team_profile(const scenario::Scenario& s, const LaunchOptions& o) {
  const std::string from_scenario = scenario::participant_profile(s);
  const std::string transport = runtime::transport_profile(
      runtime::resolve_qos_settings(scenario::qos_settings(s)).transport);
  if (!o.profile.empty() && !transport.empty() && o.profile != transport) {
    throw std::invalid_argument("--profile " + o.profile +
                                " contradicts the scenario's qos transport (profile " + transport +
                                ")");
  }
  return !o.profile.empty() ? o.profile : from_scenario;
}

std::string team_qos(const scenario::Scenario& s) {
  return runtime::format_qos_settings(scenario::qos_settings(s));
}

std::vector<int> first_matches(const std::vector<ProcessSpec>& plan,
                               const std::vector<std::string>& globs, const std::string& field) {
  std::vector<int> match(plan.size(), -1);
  std::vector<bool> used(globs.size(), false);
  for (std::size_t p = 0; p < plan.size(); ++p) {
    for (std::size_t g = 0; g < globs.size(); ++g) {
      if (::fnmatch(globs[g].c_str(), plan[p].name.c_str(), 0) == 0) {
        match[p] = static_cast<int>(g);
        used[g] = true;
        break;
      }
    }
  }
  for (std::size_t g = 0; g < globs.size(); ++g) {
    if (!used[g]) {
      std::string names;
      for (const auto& proc : plan) names += (names.empty() ? "" : ", ") + proc.name;
      throw std::invalid_argument(field + "[" + std::to_string(g) + "]: '" + globs[g] +
                                  "' matches no process of the team (processes: " + names + ")");
    }
  }
  return match;
}

namespace {
/// The value of the last `flag` in `argv`: nullptr without one; `missing` is set when the flag
/// is the last word.
const std::string* last_flag_value(const std::vector<std::string>& argv, const std::string& flag,
                                   bool* missing) {
  const auto at = std::find(argv.rbegin(), argv.rend(), flag);
  *missing = at == argv.rbegin() && at != argv.rend();
  return at == argv.rend() || *missing ? nullptr : &*(at - 1);
}
}  // namespace

std::string rt_priority_refusal(const std::vector<std::string>& argv,
                                const std::function<std::string(int)>& can_set) {
  bool missing = false;
  const std::string* value = last_flag_value(argv, "--rt-priority", &missing);
  if (missing) return "--rt-priority without a value";
  if (value == nullptr) return "";
  const std::string& text = *value;
  int priority = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), priority);
  if (ec != std::errc() || end != text.data() + text.size()) {
    return "--rt-priority '" + text + "' is not an integer";
  }
  const std::string why = can_set(priority);
  if (why.empty()) return "";
  return "--rt-priority " + text + ", which this user may not set here: " + why;
}

std::string cpus_refusal(const std::vector<std::string>& argv,
                         const std::function<std::string(const std::string&)>& can_use) {
  bool missing = false;
  const std::string* value = last_flag_value(argv, "--cpus", &missing);
  if (missing) return "--cpus without a value";
  if (value == nullptr) return "";
  const std::string why = can_use(*value);
  if (why.empty()) return "";
  return "--cpus " + *value + ", which this process may not use here: " + why;
}

std::string scheduling_refusal(const std::vector<std::string>& argv,
                               const std::function<std::string(int)>& can_set_priority,
                               const std::function<std::string(const std::string&)>& can_use) {
  const std::string why = rt_priority_refusal(argv, can_set_priority);
  return why.empty() ? cpus_refusal(argv, can_use) : why;
}

namespace {
/// scheduling { }: --rt-priority and --cpus of the first entry matching each process.
void apply_scheduling(const scenario::Scenario& s, std::vector<ProcessSpec>& plan) {
  std::vector<std::string> globs;
  for (const auto& e : s.scheduling()) globs.push_back(e.process());
  const std::vector<int> match = first_matches(plan, globs, "scheduling");
  for (std::size_t p = 0; p < plan.size(); ++p) {
    if (match[p] < 0) continue;
    const scenario::Scheduling& e = s.scheduling(match[p]);
    if (e.fifo_priority() > 0) {
      plan[p].argv.insert(plan[p].argv.end(), {"--rt-priority", std::to_string(e.fifo_priority())});
    }
    if (!e.cpus().empty()) {
      plan[p].argv.insert(plan[p].argv.end(), {"--cpus", e.cpus()});
    }
  }
}
}  // namespace

std::vector<ProcessSpec> plan_team(const scenario::Scenario& s, const LaunchOptions& o) {
  if (s.ugvs_size() == 0) {
    throw std::invalid_argument("scenario '" + s.name() + "' has no UGVs");
  }
  const std::string mode = effective_time_mode(s, o);
  if (mode != "realtime" && mode != "lockstep") {
    throw std::invalid_argument("time mode must be realtime or lockstep, not '" + mode + "'");
  }
  const bool lockstep = mode == "lockstep";
  const bool ideal = s.ideal_kinematics();
  const std::string profile = team_profile(s, o);
  const std::string qos = team_qos(s);
  if (lockstep && runtime::resolve_qos_settings(scenario::qos_settings(s)).reliable ==
                      std::optional<bool>(false)) {
    throw std::invalid_argument(
        "qos reliability BEST_EFFORT cannot run in lockstep (a lost sample would hold its tick); "
        "use realtime, or reliable streams");
  }
  const std::string bin = o.bin_dir + "/";

  std::string ids;
  for (const auto& u : s.ugvs()) {
    ids += (ids.empty() ? "" : ",") + std::to_string(u.id());
  }
  std::vector<ProcessSpec> plan;
  const auto common = [&](const std::string& name) {
    std::vector<std::string> a = {
        "--name", name,          "--domain",  std::to_string(o.domain), "--time-mode",
        mode,     "--log-level", o.log_level, "--exit-with-parent"};
    if (!profile.empty()) {
      a.insert(a.end(), {"--profile", profile});
    }
    if (!qos.empty()) {
      a.insert(a.end(), {"--qos", qos});
    }
    return a;
  };
  const auto add = [&](ProcessSpec p, const std::vector<std::string>& extra) {
    const auto c = common(p.name);
    p.argv.insert(p.argv.end(), c.begin(), c.end());
    p.argv.insert(p.argv.end(), extra.begin(), extra.end());
    plan.push_back(std::move(p));
  };

  // Controllers: the scenario lists them (hot standby by ownership strength); default one.
  std::vector<scenario::ControllerSpec> controllers(s.controllers().begin(), s.controllers().end());
  if (controllers.empty()) {
    scenario::ControllerSpec c;
    c.set_kind("multitask");
    c.set_name("controller");
    c.set_ownership_strength(10);
    controllers.push_back(c);
  }
  std::set<std::string> names;
  for (auto& c : controllers) {
    if (c.kind().empty()) c.set_kind("multitask");
    if (c.name().empty())
      c.set_name(names.empty() ? "controller" : "controller_" + std::to_string(names.size() + 1));
    if (!names.insert(c.name()).second) {
      throw std::invalid_argument("two controllers are named '" + c.name() + "'");
    }
  }
  // In lockstep the robot agents consume the command of the same tick from the strongest one.
  std::string primary = controllers.front().name();
  int best = controllers.front().ownership_strength();
  for (const auto& c : controllers) {
    if (c.ownership_strength() > best) {
      best = c.ownership_strength();
      primary = c.name();
    }
  }

  std::vector<std::string> lockstep_agents;
  if (!o.recording_path.empty()) {
    // First, so that it is matched before anything else publishes.
    add({"recorder", "recorder", {bin + "agents/recorder/coop_record"}, false},
        {"--out", o.recording_path, "--scenario-name", s.name(), "--scenario-seed",
         std::to_string(s.seed())});
    lockstep_agents.push_back("recorder");
  }
  add({"mission", "mission", {bin + "agents/mission/coop_mission"}, true},
      {"--scenario", o.scenario_path});
  // The robots' start placements are known to the operator (the scenario): they seed the
  // localizer's identities, as a team that starts at rest cannot be identified from motion.
  std::string priors;
  for (const auto& u : s.ugvs()) {
    priors += (priors.empty() ? "" : ",") + std::to_string(u.id()) + ":" + fmt(u.position_m().x()) +
              ":" + fmt(u.position_m().y()) + ":" + fmt(u.heading_rad());
  }
  add({"localizer", "localizer", {bin + "agents/localizer/coop_localizer"}, true},
      {"--ugv-ids", ids, "--prior", priors, "--uav-start",
       fmt(s.uav().position_m().x()) + "," + fmt(s.uav().position_m().y())});
  lockstep_agents.push_back("localizer");
  for (const auto& c : controllers) {
    std::vector<std::string> extra = {"--kind",
                                      c.kind(),
                                      "--ugv-ids",
                                      ids,
                                      "--scenario",
                                      o.scenario_path,
                                      "--ownership-strength",
                                      std::to_string(c.ownership_strength())};
    if (lockstep) extra.insert(extra.end(), {"--lockstep-after", "localizer"});
    add({c.name(), "controller", {bin + "agents/controller/coop_controller"}, c.restart()}, extra);
    lockstep_agents.push_back(c.name());
  }
  add({"weighting", "weighting", {bin + "agents/weighting/coop_weighting"}, true},
      {"--k-oa", fmt(s.mission().k_oa_s_m()), "--ugv-ids", ids});
  lockstep_agents.push_back("weighting");
  {
    std::vector<std::string> extra;
    if (ideal) extra.push_back("--ideal-kinematics");
    if (lockstep) extra.insert(extra.end(), {"--lockstep-after", primary});
    add({"uav", "uav", {bin + "agents/uav/coop_uav"}, true}, extra);
    lockstep_agents.push_back("uav");
  }
  for (const auto& u : s.ugvs()) {
    const std::string name = "ugv_" + std::to_string(u.id());
    std::vector<std::string> extra = {
        "--id", std::to_string(u.id()),  "--x",       fmt(u.position_m().x()),
        "--y",  fmt(u.position_m().y()), "--heading", fmt(u.heading_rad())};
    if (ideal) extra.push_back("--ideal-kinematics");
    if (!s.oa_policy().empty()) extra.insert(extra.end(), {"--oa-policy", s.oa_policy()});
    if (s.rates().has_oa_hz()) extra.insert(extra.end(), {"--oa-rate", fmt(s.rates().oa_hz())});
    if (lockstep) extra.insert(extra.end(), {"--lockstep-after", primary});
    add({name, "ugv", {bin + "agents/ugv/coop_ugv"}, true}, extra);
    lockstep_agents.push_back(name);
  }
  {
    std::vector<std::string> extra = {"--scenario", o.scenario_path};
    if (o.duration_s >= 0.0) extra.insert(extra.end(), {"--duration", fmt(o.duration_s)});
    if (lockstep) {
      std::string list;
      for (const auto& a : lockstep_agents) list += (list.empty() ? "" : ",") + a;
      extra.insert(extra.end(), {"--lockstep-agents", list});
    }
    // The simulator starts last so that in realtime mode every agent is already listening.
    add({"sim", "sim", {bin + "sim/app/coop_sim"}, false}, extra);
  }
  apply_scheduling(s, plan);
  return plan;
}

}  // namespace coop::coopctl
