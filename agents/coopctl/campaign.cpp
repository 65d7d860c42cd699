#include "campaign.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "coop/mcap/cdr.hpp"
#include "coop/mcap/reader.hpp"

namespace coop::coopctl {

namespace {

/// The first time >= from (and < until) at which pred(task sample) holds, or -1.
template <class Pred>
double first_task(const RunSeries& run, double from, double until, Pred pred) {
  for (const TaskSample& x : run.task) {
    if (x.t >= from && x.t < until && pred(x)) {
      return x.t;
    }
  }
  return -1.0;
}

template <class Pred>
double first_status(const std::vector<RecordedStatus>& statuses, double from, double until,
                    Pred pred) {
  for (const RecordedStatus& s : statuses) {
    if (s.t >= from && s.t < until && pred(s)) {
      return s.t;
    }
  }
  return -1.0;
}

bool has_ugv(const TaskSample& x, std::uint32_t id) { return x.ugv_speed.count(id) != 0; }

/// The earlier of two detection times (negative: none).
double earliest(double a, double b) {
  if (a < 0.0) return b;
  if (b < 0.0) return a;
  return std::min(a, b);
}

/// Lockstep: the simulator's first report (kind "lockstep": the agent dropped for a missed tick,
/// or replaced by a new process) about `target` in [from, until), or -1. While the simulator
/// waits for a dead agent no sim time passes, so the controller cannot see a process that is
/// restarted within the lockstep timeout: the simulator, which waits for it, does.
double lockstep_report(const std::vector<RecordedEvent>& events, const std::string& target,
                       double from, double until) {
  for (const RecordedEvent& x : events) {
    if (x.kind == "lockstep" && x.target == target && x.t >= from && x.t < until &&
        x.detail.rfind("is back", 0) != 0) {
      return x.t;
    }
  }
  return -1.0;
}

constexpr const char* kLockstepRule = "; lockstep: or the simulator drops or replaces it";

constexpr std::uint32_t kSafe = 1;
constexpr std::uint32_t kStaleEstimate = 16;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) {
    return NAN;
  }
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(k, v.size() - 1)];
}

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

CampaignOutcome judge_campaign(const RunSeries& run, const std::vector<RecordedEvent>& events,
                               const std::vector<RecordedStatus>& statuses) {
  CampaignOutcome out;
  std::vector<RecordedEvent> faults;
  for (const RecordedEvent& e : events) {
    // The injection itself, not its scheduled end (SIGCONT) or refused requests.
    if (e.kind == "fault" && e.detail.rfind("SIGCONT", 0) != 0) {
      faults.push_back(e);
    }
  }
  const double end = run.task.empty() ? 0.0 : run.task.back().t + 1e-9;
  for (std::size_t k = 0; k < faults.size(); ++k) {
    const RecordedEvent& e = faults[k];
    FaultOutcome f;
    f.at_s = e.t;
    f.target = e.target;
    f.signal = e.detail.substr(0, e.detail.find(' '));
    const double next = k + 1 < faults.size() ? faults[k + 1].t : end;
    // The error level before the fault: what "recovered" returns to (with a floor).
    double before = 0.0;
    for (const TaskSample& x : run.task) {
      if (x.t >= e.t - 1.0 && x.t < e.t) before = std::max(before, x.e_p_norm);
    }
    const double ok_ep = std::max(0.02, 1.5 * before);
    double det = -1.0;
    double rec = -1.0;
    const double lockstep = lockstep_report(events, e.target, e.t, next);
    if (e.target.rfind("ugv_", 0) == 0) {
      const auto id = static_cast<std::uint32_t>(std::stoul(e.target.substr(4)));
      f.detection_rule = "controller drops UGV " + e.target.substr(4) + " from the active set";
      det =
          earliest(first_task(run, e.t, next, [&](const TaskSample& x) { return !has_ugv(x, id); }),
                   lockstep);
      if (det >= 0.0) {
        rec = first_task(run, det, next, [&](const TaskSample& x) {
          return has_ugv(x, id) && (x.flags & kSafe) == 0 && x.e_p_norm <= ok_ep;
        });
      }
    } else if (e.target == "localizer") {
      f.detection_rule = "controller commands a safe hold (stale estimate)";
      det = earliest(
          first_task(run, e.t, next,
                     [](const TaskSample& x) { return (x.flags & (kSafe | kStaleEstimate)) != 0; }),
          lockstep);
      if (det >= 0.0) {
        rec = first_task(run, det, next, [&](const TaskSample& x) {
          return (x.flags & (kSafe | kStaleEstimate)) == 0 && x.active > 0 && x.e_p_norm <= ok_ep;
        });
      }
    } else if (e.target == "uav") {
      // The simulator holds the UAV once its command is stale; in lockstep the simulator may
      // already be waiting for the dead agent (no sim time passes), so the supervisor's exit
      // report counts as detection too.
      f.detection_rule = "simulator holds the UAV (stale command) or the UAV agent's exit";
      const double stale = first_status(statuses, e.t, next, [](const RecordedStatus& s) {
        return s.agent == "sim" && s.detail.find("cmd uav STALE") != std::string::npos;
      });
      double exited = -1.0;
      double restarted = -1.0;
      for (const RecordedEvent& x : events) {
        if (x.t >= e.t && x.t < next && x.target == "uav") {
          if (x.kind == "exit" && exited < 0.0) exited = x.t;
          if (x.kind == "restart" && restarted < 0.0) restarted = x.t;
        }
      }
      det = earliest(stale >= 0.0 && (exited < 0.0 || stale < exited) ? stale : exited, lockstep);
      if (det >= 0.0) {
        double back = stale >= 0.0 ? first_status(statuses, stale, next,
                                                  [](const RecordedStatus& s) {
                                                    return s.agent == "sim" &&
                                                           s.detail.find("cmd uav fresh") !=
                                                               std::string::npos;
                                                  })
                                   : restarted;
        if (back >= 0.0) {
          rec = first_task(run, back, next, [&](const TaskSample& x) {
            return (x.flags & kSafe) == 0 && x.e_p_norm <= ok_ep;
          });
        }
      }
    } else {
      // A controller (or any other agent): the robots' agents go safe on their command
      // deadline, or the task status stops; recovered when a controller drives again.
      f.detection_rule = "robots go safe or the task status stops";
      double last = -1.0;
      for (const TaskSample& x : run.task) {
        if (x.t >= e.t && x.t < next) {
          if (last >= 0.0 && x.t - last > 0.2 && det < 0.0) det = last + 0.2;
          last = x.t;
        }
      }
      const double safe = first_status(statuses, e.t, next, [](const RecordedStatus& s) {
        return s.state == "AGENT_SAFE" && s.agent.rfind("ugv_", 0) == 0;
      });
      if (safe >= 0.0 && (det < 0.0 || safe < det)) det = safe;
      if (last >= 0.0 && last < next - 0.5 && det < 0.0) det = last + 0.2;  // never resumed
      det = earliest(det, lockstep);
      if (det >= 0.0) {
        rec = first_task(run, det, next, [&](const TaskSample& x) {
          return (x.flags & kSafe) == 0 && x.e_p_norm <= ok_ep;
        });
      }
    }
    if (lockstep >= 0.0 || std::any_of(events.begin(), events.end(), [](const RecordedEvent& x) {
          return x.kind == "lockstep";
        })) {
      f.detection_rule += kLockstepRule;
    }
    f.detected = det >= 0.0;
    f.detection_s = f.detected ? det - e.t : -1.0;
    f.recovered = rec >= 0.0;
    f.recovery_s = f.recovered ? rec - e.t : -1.0;
    const double until = f.recovered ? rec : next;
    std::size_t cycles = 0;
    for (const TaskSample& x : run.task) {
      if (x.t >= e.t && x.t <= until && x.active > 0) {
        f.max_ep = std::max(f.max_ep, x.e_p_norm);
        ++cycles;
      }
    }
    if (cycles == 0) {
      f.max_ep = NAN;  // no task cycle over the team meanwhile (no controller)
    }
    out.faults.push_back(f);
  }
  bool contact = false;
  for (const TruthSample& t : run.truth) {
    if (t.contact && !contact) ++out.collisions;
    contact = t.contact;
  }
  return out;
}

CampaignOutcome analyze_campaign(const std::string& mcap_path) {
  RunSeries run = load_run(mcap_path);
  std::vector<RecordedEvent> events;
  std::vector<RecordedStatus> statuses;
  mcap::Reader reader = mcap::Reader::open(mcap_path);
  std::map<std::uint16_t, std::unique_ptr<mcap::CdrSchema>> decoders;
  std::map<std::uint16_t, std::map<std::string, std::size_t>> column;
  const auto decoder = [&](const mcap::Channel& c) -> const mcap::CdrSchema* {
    auto it = decoders.find(c.id);
    if (it == decoders.end()) {
      const auto& s = reader.schemas().at(c.schema_id);
      auto d = std::make_unique<mcap::CdrSchema>(s.data, s.name);
      for (std::size_t i = 0; i < d->columns().size(); ++i) column[c.id][d->columns()[i]] = i;
      it = decoders.emplace(c.id, std::move(d)).first;
    }
    return it->second.get();
  };
  const mcap::ScanReport report = reader.scan([&](const mcap::MessageView& m) {
    const std::string& topic = m.channel->topic;
    if (topic != "coop/events" && topic != "coop/status") {
      return;
    }
    const auto v = decoder(*m.channel)->decode(m.data, m.size);
    const auto& col = column[m.channel->id];
    const double t = std::stod(v[col.at("header.sim_time_s")]);
    if (topic == "coop/events") {
      events.push_back({t, v[col.at("kind")], v[col.at("target")], v[col.at("detail")]});
    } else {
      statuses.push_back({t, v[col.at("agent")], v[col.at("state")], v[col.at("detail")]});
    }
  });
  std::stable_sort(events.begin(), events.end(),
                   [](const RecordedEvent& a, const RecordedEvent& b) { return a.t < b.t; });
  std::stable_sort(statuses.begin(), statuses.end(),
                   [](const RecordedStatus& a, const RecordedStatus& b) { return a.t < b.t; });
  CampaignOutcome out = judge_campaign(run, events, statuses);
  out.recording_finished = report.finished;
  out.lost_records = report.errors.size() + (report.truncated ? 1 : 0);
  out.warnings = report.warnings;
  out.warnings.insert(out.warnings.end(), run.warnings.begin(), run.warnings.end());
  return out;
}

std::string campaign_table(const CampaignOutcome& c) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof(line), "%3s %8s  %-11s %-8s %-9s %8s  %-9s %8s  %9s\n", "#", "t (s)",
                "target", "signal", "detected", "after s", "recovered", "after s", "max |e_p|");
  out += line;
  std::vector<double> det;
  std::vector<double> rec;
  int detected = 0;
  int recovered = 0;
  for (std::size_t k = 0; k < c.faults.size(); ++k) {
    const FaultOutcome& f = c.faults[k];
    std::snprintf(line, sizeof(line), "%3zu %8.2f  %-11s %-8s %-9s %8.3f  %-9s %8.3f  %9.4f\n",
                  k + 1, f.at_s, f.target.c_str(), f.signal.c_str(), f.detected ? "yes" : "NO",
                  f.detection_s, f.recovered ? "yes" : "NO", f.recovery_s, f.max_ep);
    out += line;
    if (f.detected) {
      ++detected;
      det.push_back(f.detection_s);
    }
    if (f.recovered) {
      ++recovered;
      rec.push_back(f.recovery_s);
    }
  }
  std::snprintf(line, sizeof(line),
                "faults %zu, detected %d (p50 %.3f s, max %.3f s), recovered %d (p50 %.2f s, max "
                "%.2f s), UGV collisions %d, lost log records %llu%s\n",
                c.faults.size(), detected, percentile(det, 0.5), percentile(det, 1.0), recovered,
                percentile(rec, 0.5), percentile(rec, 1.0), c.collisions,
                static_cast<unsigned long long>(c.lost_records),
                c.recording_finished ? "" : " (recording unfinished)");
  out += line;
  return out;
}

std::string campaign_json(const CampaignOutcome& c) {
  const auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof(b), "%.6g", v);
    return std::isfinite(v) ? std::string(b) : std::string("null");
  };
  std::string out = "{\n  \"faults\": [\n";
  std::vector<double> det;
  std::vector<double> rec;
  for (std::size_t k = 0; k < c.faults.size(); ++k) {
    const FaultOutcome& f = c.faults[k];
    out += "    {\"at_s\": " + num(f.at_s) + ", \"target\": \"" + escape(f.target) +
           "\", \"signal\": \"" + escape(f.signal) + "\", \"detection_rule\": \"" +
           escape(f.detection_rule) + "\", \"detected\": " + (f.detected ? "true" : "false") +
           ", \"detection_s\": " + (f.detected ? num(f.detection_s) : "null") +
           ", \"recovered\": " + (f.recovered ? "true" : "false") +
           ", \"recovery_s\": " + (f.recovered ? num(f.recovery_s) : "null") +
           ", \"max_ep\": " + num(f.max_ep) + "}" + (k + 1 < c.faults.size() ? "," : "") + "\n";
    if (f.detected) det.push_back(f.detection_s);
    if (f.recovered) rec.push_back(f.recovery_s);
  }
  out += "  ],\n  \"totals\": {\"faults\": " + std::to_string(c.faults.size()) +
         ", \"detected\": " + std::to_string(det.size()) +
         ", \"detection_p50_s\": " + num(percentile(det, 0.5)) +
         ", \"detection_max_s\": " + num(percentile(det, 1.0)) +
         ", \"recovered\": " + std::to_string(rec.size()) +
         ", \"recovery_p50_s\": " + num(percentile(rec, 0.5)) +
         ", \"recovery_max_s\": " + num(percentile(rec, 1.0)) +
         ", \"collisions\": " + std::to_string(c.collisions) +
         ", \"lost_records\": " + std::to_string(c.lost_records) +
         ", \"recording_finished\": " + (c.recording_finished ? "true" : "false") + "}\n}\n";
  return out;
}

}  // namespace coop::coopctl
