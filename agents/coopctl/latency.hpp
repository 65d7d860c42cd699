/// @file
/// `coopctl latency`: hop latency, jitter, losses and end-to-end latency along the control
/// chain, per topic, from a recorded MCAP log or from live samples on a domain. Both feed the
/// DDS-free statistics of latency_stats.hpp.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "coop/runtime/qos_settings.hpp"
#include "latency_stats.hpp"

namespace coop::coopctl {

/// Reads `path` (an MCAP recording of coop_record) and computes the figures; the receive time of
/// a sample is its MCAP log_time (the recorder's wall clock at reception). Throws
/// std::runtime_error naming the file when it cannot be read or is not MCAP; a truncated file
/// (killed recorder) is read to its last complete record and noted in the report.
/// Deadline misses are counted on the topics with a deadline, as the endpoints would under
/// `qos` (the recorded team's settings; the table's deadlines when empty).
/// Only messages logged within `window` count (a stream's first sample in it starts its
/// sequence), e.g. the steady window of `coopctl scale`; the notes describe the whole file.
/// `whole`, if given, receives the figures of the whole recording from the same scan.
struct LogWindow {
  std::uint64_t from_ns = 0;  ///< MCAP log_time, wall clock ns
  std::uint64_t to_ns = std::numeric_limits<std::uint64_t>::max();
  /// Also, seconds after the recording's first message (`coopctl latency --from/--to`).
  double from_s = 0.0;
  double to_s = std::numeric_limits<double>::infinity();
};
latency::Report latency_from_mcap(const std::string& path, const runtime::QosSettings& qos = {},
                                  const LogWindow& window = {}, latency::Report* whole = nullptr);

struct LiveLatencyOptions {
  int domain = 0;
  std::string profile;                 ///< participant profile ("" = default)
  std::string time_mode = "realtime";  ///< lockstep: the readers use the _lockstep QoS variants
  double duration_s = 10.0;
  std::string qos;  ///< the team's --qos settings ("" = $COOP_QOS, else the XML profiles)
};

/// Subscribes to every topic of the table on the domain for the duration (or until SIGINT /
/// SIGTERM) and computes the figures; receive time = wall clock in the reader callback.
/// Throws coop::dds::DdsError when the participant cannot be created.
latency::Report latency_live(const LiveLatencyOptions& options);

/// `coopctl latency ...`; argv[0] is "latency". Returns the exit code (0, 1 failure, 2 usage).
/// `--ping` / `--pong` run the round-trip mode of ping.hpp.
int latency_command(int argc, char** argv);

}  // namespace coop::coopctl
