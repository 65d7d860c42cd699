/// @file
/// Per-stream reception statistics: sample count, sequence gaps (losses), reordering and
/// one-way latency percentiles from the source wall-clock stamp.
#pragma once

#include <cstdint>
#include <vector>

namespace coop::runtime {

struct LatencySummary {
  std::uint64_t count = 0;
  double p50_us = 0.0;
  double p90_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
  double jitter_us = 0.0;  ///< standard deviation of the latency
};

/// Percentiles, mean and jitter of latencies in microseconds (count 0 for none).
LatencySummary summarize_latency_us(std::vector<double> samples_us);

/// Statistics of one writer's sequence-numbered stream, as seen by one reader.
class StreamStats {
 public:
  /// Records one sample: its writer sequence number (from 1) and its send/receive wall stamps.
  void add(std::uint64_t seq, std::int64_t sent_ns, std::int64_t received_ns);

  std::uint64_t received() const { return received_; }
  /// Samples missing between the lowest and the highest sequence number seen (no duplicates:
  /// DDS delivers each sample at most once per reader).
  std::uint64_t lost() const;
  /// Samples that arrived with a sequence number not above the highest seen so far.
  std::uint64_t out_of_order() const { return out_of_order_; }
  std::uint64_t last_seq() const { return max_seq_; }
  /// Latency percentiles over the samples recorded since the last reset_window().
  LatencySummary window_latency() const;
  /// Latency percentiles over every sample (up to the retained history).
  LatencySummary total_latency() const;
  void reset_window() { window_.clear(); }

 private:
  std::uint64_t received_ = 0;
  std::uint64_t first_seq_ = 0;
  std::uint64_t max_seq_ = 0;
  std::uint64_t out_of_order_ = 0;
  std::vector<double> window_;
  std::vector<double> all_;
};

}  // namespace coop::runtime
