/// @file
/// `coopctl topic echo|hz TOPIC`: any topic of the table, on a running team, printed field by
/// field (decoded with the topic's own IDL, as recorded) or measured for rate and gaps.
#pragma once

#include <cstdint>
#include <string>

namespace coop::coopctl {

struct TopicToolOptions {
  int domain = 0;
  std::string profile;      ///< participant profile (default: coop's)
  long robot_id = -1;       ///< keyed topics: only this robot/agent id (-1: all)
  std::uint64_t count = 0;  ///< echo: stop after this many samples (0: until Ctrl-C)
  double duration_s = 0.0;  ///< stop after this long, s (0: until Ctrl-C / count)
  double window_s = 1.0;    ///< hz: report period, s
  bool csv = false;         ///< echo: one CSV row per sample (header first)
};

/// Rate statistics over a sliding set of arrival times (wall clock, ns), per key.
class RateMeter {
 public:
  struct Figures {
    std::uint64_t samples = 0;  ///< in the window
    double rate_hz = 0.0;
    double min_gap_s = 0.0;
    double max_gap_s = 0.0;
    double std_gap_s = 0.0;
    std::uint64_t seq_gaps = 0;  ///< samples missing by sequence number since the start
  };
  /// Records one sample of sequence number `seq` (0: unknown) arriving at `now_ns`.
  void add(std::int64_t now_ns, std::uint64_t seq);
  /// Figures over the samples since the last call, then starts a new window.
  Figures window();
  std::uint64_t total() const { return total_; }

 private:
  std::int64_t last_ns_ = -1;
  std::uint64_t last_seq_ = 0;
  std::uint64_t total_ = 0;
  std::uint64_t seq_gaps_ = 0;
  std::uint64_t n_ = 0;
  double sum_ = 0.0;
  double sum2_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
  std::int64_t window_start_ns_ = -1;
  std::int64_t window_last_ns_ = -1;
};

/// Prints every sample of `topic` (YAML-like blocks, or CSV rows). Returns the exit code.
int topic_echo(const std::string& topic, const TopicToolOptions& options);
/// Prints, every window, the arrival rate, gap statistics and sequence gaps (per robot for
/// keyed topics). Returns the exit code.
int topic_hz(const std::string& topic, const TopicToolOptions& options);
/// Listens to discovery for `options.duration_s` (default 2 s) and prints every writer and
/// reader of `topic` (empty: of every topic), who it is, its matching QoS, and each pair that
/// cannot match (topic_graph.hpp). Exit 0; 4 when a mismatch is shown; 1 when nothing was found.
int topic_info(const std::string& topic, const TopicToolOptions& options);

}  // namespace coop::coopctl
