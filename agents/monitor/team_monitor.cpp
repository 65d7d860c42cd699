#include "team_monitor.hpp"

#include <cstdio>

namespace coop::monitor {

bool TeamMonitor::on_status(const StatusSample& s) {
  if (s.agent == self_ || s.agent.empty()) {
    return false;
  }
  const bool is_new = agents_.count(s.agent) == 0;
  AgentView& v = agents_[s.agent];
  v.role = s.role;
  v.state = s.state;
  v.detail = s.detail;
  v.alive = true;
  v.overruns = s.overruns;
  v.catch_ups = s.catch_ups;
  v.rejected = s.rejected;
  v.qos_mismatches = s.qos_mismatches;
  v.stale = s.stale;
  ++v.samples_in_window;
  v.stats.add(s.seq, s.sent_ns, s.received_ns);
  return is_new;
}

bool TeamMonitor::on_liveliness_lost(const std::string& agent) {
  auto it = agents_.find(agent);
  if (it == agents_.end()) {
    return false;
  }
  it->second.alive = false;
  return true;
}

std::vector<std::string> TeamMonitor::report(double interval_s) {
  std::vector<std::string> lines;
  for (auto& [name, v] : agents_) {
    const runtime::LatencySummary lat = v.stats.window_latency();
    const double rate =
        interval_s > 0.0 ? static_cast<double>(v.samples_in_window) / interval_s : 0.0;
    char line[320];
    std::snprintf(line, sizeof(line),
                  "%-16s %-10s %-9s %6.1f Hz  seq %-6llu lost %-4llu latency p50 %7.1f us "
                  "p99 %7.1f us  %s%s%s",
                  name.c_str(), v.role.c_str(), v.state.c_str(), rate,
                  static_cast<unsigned long long>(v.stats.last_seq()),
                  static_cast<unsigned long long>(v.stats.lost()), lat.p50_us, lat.p99_us,
                  v.alive ? "alive" : "NOT ALIVE", v.detail.empty() ? "" : "  ", v.detail.c_str());
    std::string text = line;
    // The agent's own counters (coop/status), when any is not zero.
    if (v.overruns + v.catch_ups + v.rejected + v.stale > 0) {
      char counters[160];
      std::snprintf(
          counters, sizeof(counters), "  overruns %llu catch-ups %llu rejected %llu stale %llu",
          static_cast<unsigned long long>(v.overruns), static_cast<unsigned long long>(v.catch_ups),
          static_cast<unsigned long long>(v.rejected), static_cast<unsigned long long>(v.stale));
      text += counters;
    }
    if (v.qos_mismatches > 0) {
      text += "  QoS MISMATCH x" + std::to_string(v.qos_mismatches) + " (its log names both ends)";
    }
    lines.emplace_back(text);
    v.samples_in_window = 0;
    v.stats.reset_window();
  }
  return lines;
}

std::size_t TeamMonitor::agents_with_samples(std::uint64_t n) const {
  std::size_t k = 0;
  for (const auto& [name, v] : agents_) {
    if (v.stats.received() >= n) {
      ++k;
    }
  }
  return k;
}

}  // namespace coop::monitor
