/// @file
/// TeamMonitor: what the monitor agent knows about every agent on the bus, built from their
/// coop/status samples and liveliness changes. No DDS here: tests drive it directly.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "coop/runtime/stream_stats.hpp"

namespace coop::monitor {

/// The fields of one coop/status sample that the monitor uses.
struct StatusSample {
  std::string agent;
  std::string role;
  std::string state;
  std::string detail;
  std::uint64_t seq = 0;
  std::int64_t sent_ns = 0;      ///< header.wall_time_ns
  std::int64_t received_ns = 0;  ///< local wall clock at reception
  std::uint64_t overruns = 0;
  std::uint64_t catch_ups = 0;
  std::uint64_t rejected = 0;
  std::uint64_t stale = 0;
  std::uint64_t qos_mismatches = 0;
};

struct AgentView {
  std::string role;
  std::string state;
  std::string detail;
  bool alive = true;
  std::uint64_t samples_in_window = 0;
  runtime::StreamStats stats;
  std::uint64_t overruns = 0;
  std::uint64_t catch_ups = 0;
  std::uint64_t rejected = 0;
  std::uint64_t stale = 0;
  std::uint64_t qos_mismatches = 0;
};

class TeamMonitor {
 public:
  /// @param self the monitor's own agent name; its samples are ignored.
  explicit TeamMonitor(std::string self) : self_(std::move(self)) {}

  /// Records a sample. Returns true if it is the first one from that agent (a new agent).
  bool on_status(const StatusSample& s);
  /// A writer's liveliness lease expired (killed or frozen). Returns false for unknown agents.
  bool on_liveliness_lost(const std::string& agent);

  /// One line per known agent for the interval since the previous report:
  /// name, role, state, rate, total samples, losses, latency p50/p99, alive flag.
  std::vector<std::string> report(double interval_s);

  /// Agents (other than self) that delivered at least `n` samples in total.
  std::size_t agents_with_samples(std::uint64_t n) const;
  const std::map<std::string, AgentView>& agents() const { return agents_; }

 private:
  std::string self_;
  std::map<std::string, AgentView> agents_;
};

}  // namespace coop::monitor
