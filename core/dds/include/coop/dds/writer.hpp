/// @file
/// Typed DataWriter over a topic of the table, with its QoS from the topic's endpoint profile.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "coop/dds/participant.hpp"
#include "coop/runtime/clock.hpp"

namespace coop::dds {

struct WriterOptions {
  /// Ownership strength for EXCLUSIVE-ownership topics (hot standby); nullopt keeps the profile's.
  std::optional<std::int32_t> ownership_strength;
  /// Overrides the table's deadline (seconds; 0 = none).
  std::optional<double> deadline_s;
  /// Overrides the endpoint profile named by the table.
  std::string qos_profile;
};

namespace detail {

/// Resolves the DataWriterQos for a topic: profile from the table (or override), then the
/// table's deadline and the options. Throws DdsError naming the topic and profile.
eprosima::fastdds::dds::DataWriterQos writer_qos(Participant& participant, const TopicInfo& info,
                                                 const WriterOptions& options);

/// Logs matches, incompatible QoS (loudly: it means silent data loss) and missed deadlines.
class WriterListener : public eprosima::fastdds::dds::DataWriterListener {
 public:
  explicit WriterListener(std::string topic) : topic_(std::move(topic)) {}
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter*,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& s) override;
  void on_offered_deadline_missed(
      eprosima::fastdds::dds::DataWriter*,
      const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& s) override;
  int matched() const { return matched_.load(); }
  std::uint64_t incompatible() const { return incompatible_.load(); }
  std::uint64_t deadline_missed() const { return deadline_missed_.load(); }

  /// The participant's peer directory, which names both ends of a mismatch (set by
  /// create_writer; nullptr: the generic line only).
  PeerDirectory* peers = nullptr;

 private:
  std::string topic_;
  std::atomic<int> matched_{0};
  std::atomic<std::uint64_t> incompatible_{0};
  std::atomic<std::uint64_t> deadline_missed_{0};
};

eprosima::fastdds::dds::DataWriter* create_writer(Participant& participant,
                                                  eprosima::fastdds::dds::Topic* topic,
                                                  const TopicInfo& info,
                                                  const WriterOptions& options,
                                                  WriterListener* listener);

}  // namespace detail

/// Publishes samples of type T. write() stamps the common header: sequence number (from 1),
/// source wall-clock time, sender, and - for a sample with no origin yet - the origin (a sensor
/// sample is its own origin). The caller sets sim_time_s and, for derived data, the origin.
template <class T>
class Writer {
 public:
  template <class PubSub>
  Writer(Participant& participant, const TopicDef<T, PubSub>& def, WriterOptions options = {})
      : participant_(participant), info_(def.info), listener_(std::string(def.info.name)) {
    writer_ =
        detail::create_writer(participant, participant.topic(def), info_, options, &listener_);
  }
  ~Writer() {
    writer_->set_listener(nullptr);
    participant_.peers().remove_local(endpoint_key(writer_->guid()));
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Stamps and publishes. Returns false (and counts it) if Fast DDS refused the sample.
  bool write(T& sample) {
    auto& h = sample.header();
    h.seq(++seq_);
    h.wall_time_ns(runtime::wall_time_ns());
    h.sender(participant_.name());
    // No origin yet, or the one this writer stamped last time (a message object reused by its
    // publisher): the sample is its own origin. A derived sample keeps the caller's origin.
    if (h.origin().wall_time_ns() == 0 ||
        (auto_origin_ns_ != 0 && h.origin().wall_time_ns() == auto_origin_ns_ &&
         h.origin().sender() == h.sender())) {
      auto_origin_ns_ = h.wall_time_ns();
      h.origin().sim_time_s(h.sim_time_s());
      h.origin().wall_time_ns(h.wall_time_ns());
      h.origin().seq(h.seq());
      h.origin().sender(h.sender());
    }
    if (!writer_->write(&sample)) {
      ++failed_;
      return false;
    }
    return true;
  }

  std::uint64_t seq() const { return seq_; }
  std::uint64_t failed() const { return failed_; }
  int matched() const { return listener_.matched(); }
  std::uint64_t deadline_missed() const { return listener_.deadline_missed(); }
  /// Readers found with a QoS this writer cannot serve (each also logged as an error).
  std::uint64_t incompatible() const { return listener_.incompatible(); }
  const TopicInfo& info() const { return info_; }
  eprosima::fastdds::dds::DataWriter* raw() { return writer_; }

 private:
  Participant& participant_;
  TopicInfo info_;
  detail::WriterListener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t seq_ = 0;
  std::int64_t auto_origin_ns_ = 0;  ///< the origin write() stamped last
  std::uint64_t failed_ = 0;
};

}  // namespace coop::dds
