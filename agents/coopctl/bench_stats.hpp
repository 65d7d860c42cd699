/// @file
/// DDS-free parts of `coopctl bench`: ddsperf's output parsed and aggregated, the record of the
/// measured samples (round trips, chain latencies), the results table with the ratios to the bare
/// Fast DDS probe, and its JSON.
#pragma once

#include <cstdint>
#include <mutex>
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

/// Hops of the chain measurement: a source, kChainHops - 1 relay processes, a sink.
constexpr int kChainHops = 4;

/// The measured samples of one configuration, by sequence number: when each was sent, and the
/// figure of its first return: the round trip of its echo (one hop), or the one-way latency from
/// its source's stamp at the chain's end. Later returns of a sample (duplicates) and samples
/// outside the armed range are ignored. Thread-safe: returns come on DDS listener threads.
class Arrivals {
 public:
  /// Measures samples base_seq .. base_seq + n - 1 from now on; forgets what came before.
  void arm(std::uint64_t base_seq, std::size_t n);
  /// Sample `seq` sent at `t_ns` (steady clock, ns).
  void sent(std::uint64_t seq, std::int64_t t_ns);
  /// The echo of `seq` back at `t_ns`: its round trip from the recorded send time.
  void echo(std::uint64_t seq, std::int64_t t_ns);
  /// Sample `seq` at the chain's end, `latency_ns` after its source stamped it.
  void arrived(std::uint64_t seq, std::int64_t latency_ns);
  /// Returns of any sample since construction, measured or not (the warm-up waits for them).
  std::uint64_t returns() const;
  /// The figure of every measured sample that was sent and came back, us, in sequence order.
  std::vector<double> figures_us() const;

 private:
  void record(std::uint64_t seq, std::int64_t figure_ns);  // with mutex_ held

  mutable std::mutex mutex_;
  std::uint64_t base_ = 0;
  std::vector<std::int64_t> sent_ns_;    ///< 0: not sent
  std::vector<std::int64_t> figure_ns_;  ///< -1: not back
  std::uint64_t returns_ = 0;
};

/// The source's steady-clock stamp (ns) as the seconds a bench sample carries in
/// header.sim_time_s (no writer changes that field), and back; within 2 ns for 100 days of uptime.
double stamp_to_s(std::int64_t t_ns);
std::int64_t stamp_from_s(double t_s);

/// One measured configuration: an implementation at one rate and QoS, over one hop or the chain.
struct Result {
  std::string impl;  ///< "ddsperf", "fastdds_bare", "coop"
  std::string qos;   ///< "best_effort" or "reliable"
  double rate_hz = 0.0;
  int hops = 1;                      ///< 1: ping-pong; kChainHops: the chain
  std::uint64_t sent = 0;            ///< pings (chain: source samples) sent (ddsperf: round trips)
  std::uint64_t received = 0;        ///< echoes (chain: samples at the sink) received
  latency::Distribution rtt_us;      ///< one hop only
  latency::Distribution one_way_us;  ///< one hop: RTT / 2; chain: sink time - source stamp
  bool ok = false;
  std::string note;  ///< why not measured, or a remark
};

/// RTT / 2 of every figure of a round-trip distribution.
latency::Distribution halve(const latency::Distribution& rtt);

/// The measured result of `impl` at this QoS, rate and number of hops, or nullptr.
const Result* find_result(const std::vector<Result>& results, const std::string& impl,
                          const std::string& qos, double rate_hz, int hops = 1);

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
/// to fastdds_bare at the same rate, QoS and hops; the one-hop rows first, then (if any) the
/// chain's in a section of their own. The JSON has them in "results" and "chain".
std::string format_table(const std::vector<Result>& results, const Conditions& conditions);
std::string to_json(const std::vector<Result>& results, const Conditions& conditions);

}  // namespace coop::coopctl::bench
