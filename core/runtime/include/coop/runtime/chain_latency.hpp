/// @file
/// End-to-end latency of a control chain where its last consumer receives it: the simulator
/// applying the wheel commands derived from its own camera frames.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "coop/runtime/stream_stats.hpp"

namespace coop::runtime {

/// For each robot, the first sample derived from each new origin counts (origin wall stamp to
/// reception); the re-sends that keep acting on the same origin do not. The same definition as
/// `coopctl latency`'s e2e_first_us. Bounded: the whole-run figures come from a uniform sample of
/// at most `max_retained` latencies (reservoir sampling, deterministic).
class ChainLatency {
 public:
  explicit ChainLatency(std::size_t max_retained = 20000) : max_retained_(max_retained) {}

  /// Returns true when the sample counted (a new origin for this robot, and a plausible
  /// latency: not negative, under 60 s).
  bool add(std::uint32_t robot_id, std::uint64_t origin_seq, std::int64_t origin_wall_ns,
           std::int64_t received_ns);

  /// Samples counted since the start.
  std::uint64_t count() const { return counted_; }
  /// Over the whole run (from the retained sample).
  LatencySummary total() const { return summarize_latency_us(retained_); }
  /// Over the samples counted since the previous call; starts a new window.
  LatencySummary take_window();

 private:
  std::size_t max_retained_;
  std::map<std::uint32_t, std::uint64_t> last_origin_;
  std::vector<double> retained_;
  std::vector<double> window_;
  std::uint64_t counted_ = 0;
  std::uint64_t rng_ = 0x9E3779B97F4A7C15ull;
};

}  // namespace coop::runtime
