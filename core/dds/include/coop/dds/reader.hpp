/// @file
/// Typed DataReader over a topic of the table: listener-callback or take-based.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "coop/dds/participant.hpp"
#include "coop/runtime/marks.hpp"

namespace coop::dds {

struct ReaderOptions {
  std::optional<double> deadline_s;  ///< overrides the table's deadline (0 = none)
  std::string qos_profile;           ///< overrides the endpoint profile named by the table
  /// Keyed per-robot topics (Header, then robot_id): only this robot's samples, through the
  /// content filter of robot_filter.hpp (applied by the writer when it can).
  std::optional<std::uint32_t> robot_id = std::nullopt;
  /// false: this reader requests no liveliness (AUTOMATIC, infinite lease), whatever the
  /// profile says. It matches any writer's liveliness and Fast DDS then keeps no per-writer
  /// lease for it: a reader of a MANUAL_BY_TOPIC topic otherwise re-arms a timer on the
  /// participant's event thread for every sample (coop/ugv/oa at N = 30: about 3000 wakes/s).
  /// For readers that only want the data (recorder, tools, the weighting gain). Such a reader
  /// reports no liveliness changes (Reader::on_liveliness refuses it).
  bool watch_liveliness = true;
  /// false: VOLATILE durability whatever the profile, so that a writer sends this reader only
  /// what it writes after the match, none of its history (the lockstep variants are transient
  /// local). For a live measuring tool joining a running team: a late joiner's history would
  /// count as deliveries, with the time since each was written as their latency.
  bool late_history = true;

  /// An observer of the data (recorder, coopctl's tools): no deadline (it must not complain
  /// about topics nobody publishes) and no liveliness.
  static ReaderOptions observer() {
    ReaderOptions o;
    o.deadline_s = 0.0;
    o.watch_liveliness = false;
    return o;
  }
};

/// A writer's liveliness changed, as seen by this reader.
struct LivelinessEvent {
  eprosima::fastrtps::rtps::InstanceHandle_t writer;  ///< publication handle of that writer
  bool alive;
};

namespace detail {

eprosima::fastdds::dds::DataReaderQos reader_qos(Participant& participant, const TopicInfo& info,
                                                 const ReaderOptions& options);

/// Lockstep (the participant's profile suffix set), periodic profiles (stream, command, actuator,
/// presence), late_history: the participant's creation time, before which a sample counts as
/// history from before this process and is left out (0 otherwise: keep every sample). The
/// lockstep variants are transient local so that a reader matched after a tick's sample was
/// written still gets it; a process that (re)joins a running team would otherwise also be
/// handed each writer's last samples, seconds old, which its agent would take as current.
std::int64_t history_cutoff_ns(Participant& participant, const TopicInfo& info,
                               const ReaderOptions& options);

class ReaderListenerBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit ReaderListenerBase(std::string topic) : topic_(std::move(topic)) {}
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override;
  void on_requested_incompatible_qos(
      eprosima::fastdds::dds::DataReader*,
      const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& s) override;
  void on_requested_deadline_missed(
      eprosima::fastdds::dds::DataReader*,
      const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override;
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& s) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                      const eprosima::fastdds::dds::SampleLostStatus& s) override;

  /// Sets the liveliness callback. The reader exists by then: a Fast DDS thread may be in
  /// on_liveliness_changed, so the callback is swapped under a lock and called from a copy.
  void set_on_liveliness(std::function<void(const LivelinessEvent&)> fn) {
    std::lock_guard<std::mutex> lock(liveliness_mutex_);
    on_liveliness_ = std::move(fn);
  }
  std::function<void(eprosima::fastdds::dds::DataReader*)> on_data;
  /// The participant's peer directory, which names both ends of a mismatch (set by
  /// create_reader; nullptr: the generic line only).
  PeerDirectory* peers = nullptr;

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    if (on_data) {
      on_data(reader);
    }
  }

  int matched() const { return matched_.load(); }
  int alive_writers() const { return alive_.load(); }
  std::uint64_t deadline_missed() const { return deadline_missed_.load(); }
  std::uint64_t lost() const { return lost_.load(); }

 private:
  std::string topic_;
  std::atomic<int> matched_{0};
  std::atomic<int> alive_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
  std::atomic<std::uint64_t> lost_{0};
  std::mutex liveliness_mutex_;
  std::function<void(const LivelinessEvent&)> on_liveliness_;
};

eprosima::fastdds::dds::DataReader* create_reader(Participant& participant,
                                                  eprosima::fastdds::dds::Topic* topic,
                                                  const TopicInfo& info,
                                                  const ReaderOptions& options,
                                                  ReaderListenerBase* listener);

}  // namespace detail

/// Receives samples of type T. With a callback, every valid sample is delivered on a Fast DDS
/// thread as it arrives (keep the callback short; copy and hand over). Without one, call take().
template <class T>
class Reader {
 public:
  using Callback = std::function<void(const T&, const eprosima::fastdds::dds::SampleInfo&)>;

  template <class PubSub>
  Reader(Participant& participant, const TopicDef<T, PubSub>& def, Callback callback = {},
         ReaderOptions options = {})
      : participant_(participant),
        info_(def.info),
        topic_name_(def.info.name),
        listener_(std::string(def.info.name)),
        callback_(std::move(callback)),
        watch_liveliness_(options.watch_liveliness),
        written_after_ns_(detail::history_cutoff_ns(participant, def.info, options)) {
    if (callback_) {
      listener_.on_data = [this](eprosima::fastdds::dds::DataReader* r) { drain(r); };
    }
    reader_ =
        detail::create_reader(participant, participant.topic(def), info_, options, &listener_);
  }
  ~Reader() {
    reader_->set_listener(nullptr);
    participant_.peers().remove_local(endpoint_key(reader_->guid()));
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes every available valid sample into `out` (appended). Returns how many.
  std::size_t take(std::vector<T>& out,
                   std::vector<eprosima::fastdds::dds::SampleInfo>* infos = nullptr) {
    std::size_t n = 0;
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || from_before_start(sample)) {
        continue;
      }
      ++received_;
      out.push_back(sample);
      if (infos != nullptr) {
        infos->push_back(info);
      }
      ++n;
    }
    return n;
  }

  /// After each sample has been handed to the callback, records (topic, sender, seq) in `table`
  /// (lockstep: the driver waits on these marks). Shared ownership: a callback in flight keeps
  /// the table alive even if its owner is destroyed before this reader.
  void set_mark_table(std::shared_ptr<runtime::MarkTable> table) {
    std::atomic_store(&marks_, std::move(table));
  }

  /// Called (on a Fast DDS thread) when a matched writer becomes alive or not alive. Throws
  /// std::logic_error on a reader made with watch_liveliness = false (it would never be called).
  void on_liveliness(std::function<void(const LivelinessEvent&)> fn) {
    if (!watch_liveliness_) {
      throw std::logic_error("reader of " + topic_name_ +
                             " was made with watch_liveliness = false: it sees no liveliness");
    }
    listener_.set_on_liveliness(std::move(fn));
  }

  std::uint64_t received() const { return received_.load(); }
  /// Samples left out as written before this participant was created (history_cutoff_ns).
  std::uint64_t history_left_out() const { return history_left_out_.load(); }
  int matched() const { return listener_.matched(); }
  int alive_writers() const { return listener_.alive_writers(); }
  std::uint64_t deadline_missed() const { return listener_.deadline_missed(); }
  const TopicInfo& info() const { return info_; }
  eprosima::fastdds::dds::DataReader* raw() { return reader_; }

 private:
  bool from_before_start(const T& sample) {
    if (written_after_ns_ == 0 || sample.header().wall_time_ns() >= written_after_ns_) {
      return false;
    }
    if (history_left_out_.fetch_add(1) == 0) {
      spdlog::debug(
          "{}: leaving out samples written before this process started (the writers' "
          "transient-local history)",
          topic_name_);
    }
    return true;
  }
  void drain(eprosima::fastdds::dds::DataReader* r) {
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&scratch_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && !from_before_start(scratch_)) {
        ++received_;
        callback_(scratch_, info);
        if (const auto marks = std::atomic_load(&marks_)) {
          marks->note(topic_name_, scratch_.header().sender().to_string(), scratch_.header().seq());
        }
      }
    }
  }

  Participant& participant_;
  TopicInfo info_;
  std::string topic_name_;
  detail::ReaderListenerBase listener_;
  Callback callback_;
  bool watch_liveliness_;
  std::int64_t written_after_ns_;
  std::shared_ptr<runtime::MarkTable> marks_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  T scratch_;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> history_left_out_{0};
};

}  // namespace coop::dds
