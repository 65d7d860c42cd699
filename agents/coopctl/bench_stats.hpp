/// @file
/// DDS-free parts of `coopctl bench`: ddsperf's output parsed and aggregated, the results table
/// with the ratios to the bare Fast DDS probe, and its JSON.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "latency_stats.hpp"

namespace coop::coopctl::bench {

/// One line of `ddsperf ping` latency output (one per second and peer), round-trip times in
/// microseconds, e.g.
/// `[29587] 2.000  vm:29586 size 256 mean 67.0us min 35.6us 50% 68.1us 90% 81.6us 99% 182.9us
///  max 182.9us cnt 100`.
struct DdsperfSecond {
  double time_s = 0.0;  ///< ddsperf's clock, s since its start
  std::uint64_t size = 0;
  double mean_us = 0.0;
  double min_us = 0.0;
  double p50_us = 0.0;
  double p90_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  std::uint64_t count = 0;
};

/// Parses one line; nullopt for any other line (participant events, CPU and RSS lines, ...).
/// Accepts the ns, us, ms and s unit suffixes.
std::optional<DdsperfSecond> parse_ddsperf_line(const std::string& line);

/// Every latency line of a ddsperf run's output, in order.
std::vector<DdsperfSecond> parse_ddsperf_output(const std::string& text);

/// The run's round-trip figures from its per-second lines, leaving out the first `skip` lines
/// (start-up, discovery). ddsperf prints percentiles per second only, so the run's p50/p90/p99
/// and mean are the count-weighted means of the per-second ones; min and max are exact.
latency::Distribution aggregate_ddsperf(const std::vector<DdsperfSecond>& seconds,
                                        std::size_t skip = 1);

/// One measured configuration: an implementation at one rate and QoS.
struct Result {
  std::string impl;  ///< "ddsperf", "fastdds_bare", "coop"
  std::string qos;   ///< "best_effort" or "reliable"
  double rate_hz = 0.0;
  std::uint64_t sent = 0;      ///< pings sent (ddsperf: round trips counted)
  std::uint64_t received = 0;  ///< echoes received
  latency::Distribution rtt_us;
  latency::Distribution one_way_us;  ///< RTT / 2
  bool ok = false;
  std::string note;  ///< why not measured, or a remark
};

/// RTT / 2 of every figure of a round-trip distribution.
latency::Distribution halve(const latency::Distribution& rtt);

/// The result of `impl` at the same rate and QoS as `r`, or nullptr.
const Result* find_result(const std::vector<Result>& results, const std::string& impl,
                          const std::string& qos, double rate_hz);

/// figure / reference; NaN when either is missing or the reference is 0.
double ratio(double figure, double reference);

struct Conditions {
  std::string machine;      ///< e.g. "2 cores, Linux 6.1"
  std::string load_before;  ///< /proc/loadavg at the start
  std::string load_after;
  std::string network;              ///< e.g. "fresh network namespace, lo only"
  std::uint64_t payload_bytes = 0;  ///< serialized sample (CDR), same for every implementation
  int domain = 0;
  std::string profile;
  double duration_s = 0.0;  ///< whole bench, wall time
};

/// The terminal table: one row per result, one-way p50/p99/max, and the ratios of p50 and p99
/// to fastdds_bare at the same rate and QoS.
std::string format_table(const std::vector<Result>& results, const Conditions& conditions);
std::string to_json(const std::vector<Result>& results, const Conditions& conditions);

}  // namespace coop::coopctl::bench
