/// @file
/// The statistics of `coopctl latency` and `coopctl bench`, free of DDS and of MCAP: percentiles,
/// sequence-number gap counting (wraparound, writer restarts, late samples), inter-arrival
/// jitter, and the per-topic figures of a set of received samples with their header stamps.
/// The same code serves a recorded MCAP log (receive time = the recorder's log_time) and live
/// samples (receive time = the wall clock in the reader callback).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

namespace coop::coopctl::latency {

/// Summary of a set of values (microseconds in every use here).
/// Percentiles are nearest-rank: p_q is the smallest value with at least q of the values at or
/// below it, so every figure is one of the measured values. `std` is the population standard
/// deviation. All zero for an empty set.
struct Distribution {
  std::uint64_t count = 0;
  double min = 0.0;
  double p50 = 0.0;
  double p90 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  double mean = 0.0;
  double std = 0.0;
};

/// Nearest-rank percentile of `sorted` (ascending), q in [0, 1]; 0 for an empty vector.
double percentile(const std::vector<double>& sorted, double q);
/// Sorts a copy of the values and summarizes them.
Distribution summarize(std::vector<double> values);

/// Counts losses in one writer's stream from its sequence numbers, in arrival order.
///
/// Sequence numbers are `bits` wide (64 for coop headers, 32 for an MCAP record's sequence
/// field) and compared modulo 2^bits, so the step from 2^bits - 1 to 0 is not a gap. A forward
/// step of d counts d - 1 lost samples. A step back to a number that was missing (at most
/// `reorder_window` behind the newest) is a late sample: it is received and no longer lost.
/// Any other step back - to a number already received, or further back than the window - is
/// a restart of the writer (a new process reusing the name, counting from 1 again; DDS delivers
/// a sample at most once per reader, so an old number cannot come back otherwise): a new
/// incarnation begins, and samples before its first one are not counted as lost (the reader
/// cannot know whether they were published before it looked). The same number twice in a row
/// is a duplicate (counted, not received twice).
class SequenceTracker {
 public:
  explicit SequenceTracker(unsigned bits = 64, std::uint64_t reorder_window = 256);

  /// Records one sample's sequence number.
  void add(std::uint64_t seq);

  std::uint64_t received() const { return received_; }
  std::uint64_t lost() const { return lost_; }
  std::uint64_t restarts() const { return restarts_; }
  std::uint64_t late() const { return late_; }
  std::uint64_t duplicates() const { return duplicates_; }
  /// The highest sequence number of the current incarnation (0 before the first sample).
  std::uint64_t last() const { return last_; }

 private:
  std::uint64_t mask_;
  std::uint64_t reorder_window_;
  bool started_ = false;
  std::uint64_t last_ = 0;
  std::vector<std::uint64_t> missing_;  ///< lost numbers within the window, oldest first
  std::uint64_t received_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t restarts_ = 0;
  std::uint64_t late_ = 0;
  std::uint64_t duplicates_ = 0;
};

/// Intervals between consecutive receive times (ns), in microseconds, after sorting the times
/// (a recording's log times may be slightly out of order across the recorder's threads).
std::vector<double> inter_arrival_us(std::vector<std::int64_t> receive_ns);

/// One received sample: the stamps of its coop header plus the time it was received.
struct SampleStamp {
  std::string sender;            ///< header.sender
  std::string key;               ///< the topic's @key as text ("" for an unkeyed topic)
  std::uint64_t seq = 0;         ///< header.seq
  std::int64_t sent_ns = 0;      ///< header.wall_time_ns (publication by the source)
  std::int64_t received_ns = 0;  ///< recorder log_time, or the wall clock at the live reader
  std::int64_t origin_ns = 0;    ///< header.origin.wall_time_ns (0 = no origin)
  std::string origin_sender;     ///< header.origin.sender
  std::uint64_t origin_seq = 0;  ///< header.origin.seq
};

/// The figures of one stream (sender, key) of a topic: an instance as one writer updates it.
struct StreamFigures {
  std::string sender;
  std::string key;
  std::uint64_t samples = 0;
  double rate_hz = 0.0;  ///< (samples - 1) / (last - first receive time)
};

/// Sequence-number figures of one writer (sender) of a topic. A coop writer numbers its samples
/// across every key it publishes (the simulator's encoders of all UGVs share one writer), so
/// gaps are counted per sender, never per key.
struct WriterFigures {
  std::string sender;
  std::uint64_t samples = 0;
  std::uint64_t lost = 0;
  std::uint64_t restarts = 0;
  std::uint64_t late = 0;
  std::uint64_t duplicates = 0;
};

/// The figures of one topic. Latencies in microseconds.
struct TopicFigures {
  std::string topic;
  std::uint64_t samples = 0;
  std::uint64_t lost = 0;  ///< summed over the writers
  std::uint64_t restarts = 0;
  std::uint64_t late = 0;
  std::uint64_t duplicates = 0;
  /// Hop latency: receive time - header.wall_time_ns.
  Distribution hop_us;
  /// Intervals between consecutive samples of each stream, pooled over the streams.
  Distribution inter_arrival_us;
  /// Jitter: standard deviation of the inter-arrival intervals (= inter_arrival_us.std).
  double jitter_us = 0.0;
  /// End to end: receive time - header.origin.wall_time_ns, over the samples derived from
  /// another sample (origin not the sample itself); for a topic whose samples are all their
  /// own origin (sensor data) it is the hop latency.
  Distribution e2e_us;
  /// Age at publication: header.wall_time_ns - origin.wall_time_ns, same samples as e2e_us.
  Distribution age_at_publication_us;
  /// End to end of the first sample of this topic derived from each origin (per key): the
  /// delay until a camera frame first produced a sample here, leaving out the re-sends of a
  /// periodic writer that keeps acting on the same origin (coopctl scale's chain figure).
  Distribution e2e_first_us;
  /// Samples whose origin is another sample (another sender or sequence number).
  std::uint64_t derived = 0;
  /// Derived samples whose origin names their own writer with an older sequence number: the
  /// publisher reused its message without clearing header.origin, so the stamp is stale.
  std::uint64_t stale_origin = 0;
  /// The most frequent origin sender among the derived samples ("" if none).
  std::string origin_sender;
  double rate_hz = 0.0;  ///< mean of the streams' rates
  /// The deadline the figures were judged by (Collector::set_deadline_us; 0 = none) and the
  /// periods of it that passed without a sample, counted per stream as a DDS reader counts
  /// requested-deadline misses: an inter-arrival gap g counts ceil(g / d) - 1 (the deadline
  /// periods that expired before the next sample came).
  double deadline_us = 0.0;
  std::uint64_t deadline_misses = 0;
  std::vector<StreamFigures> streams;
  std::vector<WriterFigures> writers;
};

/// The control chain, upstream first: camera sample -> localizer estimate -> controller
/// commands -> robot actuation (ideal kinematics: coop/sim/*_velocity; full dynamics: rotor and
/// wheel speeds).
const std::vector<std::string>& control_chain_topics();

struct Report {
  std::string source;       ///< the MCAP file, or "live domain D"
  std::string mode;         ///< "recording" or "live"
  double duration_s = 0.0;  ///< first to last receive time
  std::uint64_t samples = 0;
  std::vector<TopicFigures> topics;  ///< in the order given to the collector (else by name)
  std::vector<std::string> notes;    ///< warnings: truncated file, unknown channels, ...
  /// The topic's figures, or nullptr.
  const TopicFigures* find(std::string_view topic) const;
};

/// Accumulates samples per topic and computes the figures. Not thread-safe.
class Collector {
 public:
  /// `topic_order`: topics listed first in the report, in this order (others follow by name).
  explicit Collector(std::vector<std::string> topic_order = {});

  void add(const std::string& topic, const SampleStamp& sample);
  /// Judges the topic's streams against a deadline (microseconds, > 0) in report().
  void set_deadline_us(const std::string& topic, double deadline_us);
  std::uint64_t samples() const { return samples_; }
  Report report() const;

 private:
  struct Topic {
    std::map<std::pair<std::string, std::string>, std::vector<std::int64_t>> receive_ns;
    std::map<std::string, std::pair<SequenceTracker, std::uint64_t>> writers;  ///< + samples
    std::vector<double> hop_us;
    std::vector<double> e2e_self_us;  ///< samples that are their own origin
    std::vector<double> e2e_derived_us;
    std::vector<double> age_derived_us;
    std::vector<double> e2e_first_us;
    std::set<std::tuple<std::string, std::uint64_t, std::string>> origins_seen;
    std::map<std::string, std::uint64_t> origin_senders;
    std::uint64_t stale_origin = 0;
  };
  std::vector<std::string> order_;
  std::map<std::string, Topic> topics_;
  std::map<std::string, double> deadlines_us_;
  std::uint64_t samples_ = 0;
  std::int64_t first_ns_ = 0;
  std::int64_t last_ns_ = 0;
};

/// The report as a terminal table: one row per topic (samples, losses, hop latency, jitter,
/// end to end), then the control chain step by step.
std::string format_table(const Report& report);
/// The same figures as JSON (times in microseconds; keys documented in agents/coopctl/README.md).
std::string to_json(const Report& report);

/// Minimal JSON text helpers shared with the bench.
std::string json_string(std::string_view s);
std::string json_number(double v);
/// {"count", "min", "p50", "p90", "p99", "max", "mean", "std"} of a distribution.
std::string json_distribution(const Distribution& d);

}  // namespace coop::coopctl::latency
