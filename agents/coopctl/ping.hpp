/// @file
/// `coopctl latency --ping` / `--pong`: the round trip of one link, measured without
/// synchronized clocks. The pong echoes every ping it receives (a coop::dds::Writer copy of it,
/// keeping the ping's origin stamp); the ping times each echo on its own steady clock, so RTT
/// and RTT / 2 need no common time between the two hosts. Topics coop/latency/ping and
/// coop/latency/pong (coop::LaserScan, keyed, endpoint profile `stream` plus the --qos
/// settings: both ends must be given the same).
#pragma once

#include <string>

namespace coop::coopctl {

struct PingOptions {
  int domain = 0;
  std::string profile;  ///< participant profile ("" = default)
  std::string qos;      ///< --qos settings ("" = $COOP_QOS, else the XML profiles)
  double rate_hz = 100.0;
  unsigned count = 1000;         ///< pings measured (after a warm-up that is not)
  unsigned payload_bytes = 256;  ///< serialized ping size, at least
  double wait_s = 10.0;          ///< ping: longest wait for a pong to match and answer
  double duration_s = 0.0;       ///< pong: echo this long (0 = until SIGINT / SIGTERM)
  std::string json_path;         ///< ping: also write the figures here
};

/// Sends `count` pings at `rate_hz`, prints RTT and RTT / 2 (p50/p90/p99/max) and losses.
/// Exit 0; 1 when no pong answered (none running, or a QoS mismatch: logged), or nothing came
/// back; 2 for bad options.
int ping_command(const PingOptions& o);

/// Echoes every ping until stopped; prints how many it echoed from how many pings. Exit 0.
int pong_command(const PingOptions& o);

}  // namespace coop::coopctl
