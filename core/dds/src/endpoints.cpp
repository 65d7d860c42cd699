#include <atomic>
#include <cstdlib>
#include <optional>
#include <string>
#include <type_traits>

#include <spdlog/spdlog.h>

#include "coop/dds/match_watch.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/robot_filter.hpp"
#include "coop/dds/writer.hpp"

namespace coop::dds::detail {

namespace fdds = eprosima::fastdds::dds;

namespace {

const char* policy_name(fdds::QosPolicyId_t id) {
  switch (id) {
    case fdds::DURABILITY_QOS_POLICY_ID:
      return "durability";
    case fdds::DEADLINE_QOS_POLICY_ID:
      return "deadline";
    case fdds::OWNERSHIP_QOS_POLICY_ID:
      return "ownership";
    case fdds::LIVELINESS_QOS_POLICY_ID:
      return "liveliness";
    case fdds::RELIABILITY_QOS_POLICY_ID:
      return "reliability";
    case fdds::DESTINATIONORDER_QOS_POLICY_ID:
      return "destination order";
    case fdds::DATAREPRESENTATION_QOS_POLICY_ID:
      return "data representation";
    default:
      return "other";
  }
}

eprosima::fastrtps::Duration_t to_duration(double seconds) {
  return seconds > 0.0 ? eprosima::fastrtps::Duration_t(seconds)
                       : eprosima::fastrtps::c_TimeInfinite;
}

/// One of our endpoints as the peer directory keeps it.
template <class Qos>
EndpointRecord local_record(std::string topic, std::string type, const Qos& qos, bool writer,
                            const eprosima::fastrtps::rtps::GuidPrefix_t& participant) {
  EndpointRecord e;
  e.topic = std::move(topic);
  e.type = std::move(type);
  e.writer = writer;
  e.qos = matching_qos(qos);
  e.participant = participant_key(participant);
  return e;
}

std::string type_name_of(fdds::DataWriter* w) { return w->get_topic()->get_type_name(); }
std::string type_name_of(fdds::DataReader* r) { return r->type().get_type_name(); }

/// Tells the directory of endpoint `e` (idempotent); true if it has named a mismatch of it.
template <class Endpoint>
bool named_by_directory(PeerDirectory* peers, const std::string& topic, Endpoint* e) {
  if (peers == nullptr || e == nullptr) {
    return false;
  }
  const std::string key = endpoint_key(e->guid());
  peers->add_local(key,
                   local_record(topic, type_name_of(e), e->get_qos(),
                                std::is_same_v<Endpoint, fdds::DataWriter>, e->guid().guidPrefix));
  return peers->reported_for(key) > 0;
}

std::string profile_of(const TopicInfo& info, const std::string& override_profile) {
  return override_profile.empty() ? std::string(info.qos) : override_profile;
}

/// The endpoint profiles of periodic data, whose reliability and depth the settings change.
bool periodic_profile(const std::string& profile) {
  return profile == "stream" || profile == "command" || profile == "actuator" ||
         profile == "presence";
}

/// The profiles whose MANUAL_BY_TOPIC liveliness lease the settings change, where they have one
/// (`command` and `actuator` have none in real time, see the profiles file; their lockstep
/// variants have one).
bool leased_profile(const std::string& profile) {
  return profile == "command" || profile == "actuator" || profile == "presence";
}

/// The deadline of an endpoint: the table's, changed by the settings, unless the options give
/// one explicitly.
double deadline_of(const TopicInfo& info, std::optional<double> option_s,
                   const runtime::QosSettings& s) {
  return option_s ? *option_s : runtime::effective_deadline_s(info.deadline_s, s);
}

/// The settings over a writer's or reader's QoS from its profile (`profile` = the table's or the
/// options' profile, before the lockstep suffix). Both ends apply the same rules.
template <class Qos>
void apply_settings(Qos& qos, const std::string& profile, const runtime::QosSettings& s) {
  if (periodic_profile(profile)) {
    if (s.reliable) {
      qos.reliability().kind =
          *s.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    }
    if (s.depth) {
      qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
      qos.history().depth = *s.depth;
      // Fast DDS refuses a depth above max_samples_per_instance; the limits grow with it.
      auto& limits = qos.resource_limits();
      if (limits.max_samples_per_instance > 0 && limits.max_samples_per_instance < *s.depth) {
        limits.max_samples_per_instance = *s.depth;
      }
      if (limits.max_samples > 0 && limits.max_instances > 0 &&
          limits.max_samples < limits.max_instances * *s.depth) {
        limits.max_samples = limits.max_instances * *s.depth;
      }
    }
  }
  if (leased_profile(profile) && s.lease_ms &&
      qos.liveliness().lease_duration != eprosima::fastrtps::c_TimeInfinite) {
    qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(*s.lease_ms * 1e-3);
  }
}

template <class Qos>
void log_endpoint(const char* what, const TopicInfo& info, const std::string& profile,
                  const Qos& qos, const runtime::QosSettings& s) {
  if (s.empty() || !spdlog::should_log(spdlog::level::debug)) {
    return;
  }
  const auto& d = qos.deadline().period;
  const auto& l = qos.liveliness().lease_duration;
  spdlog::debug(
      "{} {}: profile {} + --qos: {}, keep-last {}, deadline {}, lease {}", info.name, what,
      profile,
      qos.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best effort",
      qos.history().depth,
      d == eprosima::fastrtps::c_TimeInfinite ? std::string("none")
                                              : std::to_string(d.to_ns() / 1000000) + " ms",
      l == eprosima::fastrtps::c_TimeInfinite ? std::string("none")
                                              : std::to_string(l.to_ns() / 1000000) + " ms");
}

}  // namespace

fdds::DataWriterQos writer_qos(Participant& participant, const TopicInfo& info,
                               const WriterOptions& options) {
  const std::string profile = profile_of(info, options.qos_profile);
  fdds::DataWriterQos qos;
  const std::string variant = profile + participant.endpoint_profile_suffix();
  if (!participant.endpoint_profile_suffix().empty() &&
      participant.publisher()->get_datawriter_qos_from_profile(variant, qos) ==
          ReturnCode_t::RETCODE_OK) {
    // the lockstep variant
  } else if (participant.publisher()->get_datawriter_qos_from_profile(profile, qos) !=
             ReturnCode_t::RETCODE_OK) {
    throw DdsError("topic " + std::string(info.name) + ": writer profile '" + profile +
                   "' not found in " + participant.profiles_file());
  }
  const runtime::QosSettings settings = participant.qos_settings();
  qos.deadline().period = to_duration(deadline_of(info, options.deadline_s, settings));
  apply_settings(qos, profile, settings);
  if (options.ownership_strength) {
    qos.ownership_strength().value = static_cast<uint32_t>(*options.ownership_strength);
  }
  log_endpoint("writer", info, profile, qos, settings);
  return qos;
}

fdds::DataReaderQos reader_qos(Participant& participant, const TopicInfo& info,
                               const ReaderOptions& options) {
  const std::string profile = profile_of(info, options.qos_profile);
  fdds::DataReaderQos qos;
  const std::string variant = profile + participant.endpoint_profile_suffix();
  if (!participant.endpoint_profile_suffix().empty() &&
      participant.subscriber()->get_datareader_qos_from_profile(variant, qos) ==
          ReturnCode_t::RETCODE_OK) {
    // the lockstep variant
  } else if (participant.subscriber()->get_datareader_qos_from_profile(profile, qos) !=
             ReturnCode_t::RETCODE_OK) {
    throw DdsError("topic " + std::string(info.name) + ": reader profile '" + profile +
                   "' not found in " + participant.profiles_file());
  }
  const runtime::QosSettings settings = participant.qos_settings();
  qos.deadline().period = to_duration(deadline_of(info, options.deadline_s, settings));
  apply_settings(qos, profile, settings);
  if (!options.watch_liveliness) {
    qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = eprosima::fastrtps::c_TimeInfinite;
  }
  // No history for a tool that asks for none, nor for a process restarted into a running
  // lockstep team: its writers' periodic history would arrive all at once, seconds old (the
  // history cutoff would leave it out, but only after the burst has gone through the port).
  if (!options.late_history || (participant.rejoining() && periodic_profile(profile))) {
    qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  }
  log_endpoint("reader", info, profile, qos, settings);
  return qos;
}

std::int64_t history_cutoff_ns(Participant& participant, const TopicInfo& info,
                               const ReaderOptions& options) {
  if (participant.endpoint_profile_suffix().empty() || !options.late_history ||
      !periodic_profile(profile_of(info, options.qos_profile))) {
    return 0;
  }
  return participant.created_wall_ns();
}

fdds::DataWriter* create_writer(Participant& participant, fdds::Topic* topic, const TopicInfo& info,
                                const WriterOptions& options, WriterListener* listener) {
  fdds::DataWriterQos qos = writer_qos(participant, info, options);
  // A writer filters for the readers whose filter class its participant knows, up to this many
  // readers (Fast DDS's default, 32, is less than a full team of UGVs).
  register_robot_filter(participant.raw());
  if (info.keyed) {
    qos.writer_resource_limits().reader_filters_allocation.maximum = 128;
  }
  // Data sharing (Fast DDS's AUTO for bounded types) runs a listener thread per reader; the
  // shared-memory transport delivers the same samples on the participant's one receive thread.
  qos.data_sharing().off();
  listener->peers = &participant.peers();  // before: Fast DDS may call it from the creation
  fdds::DataWriter* writer =
      participant.publisher()->create_datawriter(topic, qos, listener, fdds::StatusMask::all());
  if (writer == nullptr) {
    throw DdsError("cannot create a writer on " + std::string(info.name) + " with profile '" +
                   profile_of(info, options.qos_profile) + "'");
  }
  named_by_directory(&participant.peers(), std::string(info.name), writer);
  return writer;
}

fdds::DataReader* create_reader(Participant& participant, fdds::Topic* topic, const TopicInfo& info,
                                const ReaderOptions& options, ReaderListenerBase* listener) {
  fdds::DataReaderQos qos = reader_qos(participant, info, options);
  qos.data_sharing().off();  // see create_writer
  register_robot_filter(participant.raw());
  fdds::TopicDescription* description = topic;
  if (options.robot_id) {
    // One filtered topic per reader (a name no other reader of this participant uses).
    static std::atomic<unsigned> filtered{0};
    const std::string name = std::string(info.name) + "/robot_" +
                             std::to_string(*options.robot_id) + "#" +
                             std::to_string(filtered.fetch_add(1));
    description = participant.raw()->create_contentfilteredtopic(
        name, topic, kRobotFilterExpression, {std::to_string(*options.robot_id)},
        kRobotFilterClass);
    if (description == nullptr) {
      throw DdsError("cannot create the robot " + std::to_string(*options.robot_id) +
                     " filter on " + std::string(info.name));
    }
  }
  listener->peers = &participant.peers();  // before: Fast DDS may call it from the creation
  fdds::DataReader* reader = participant.subscriber()->create_datareader(description, qos, listener,
                                                                         fdds::StatusMask::all());
  if (reader == nullptr) {
    throw DdsError("cannot create a reader on " + std::string(info.name) + " with profile '" +
                   profile_of(info, options.qos_profile) + "'");
  }
  named_by_directory(&participant.peers(), std::string(info.name), reader);
  return reader;
}

void WriterListener::on_publication_matched(fdds::DataWriter*,
                                            const fdds::PublicationMatchedStatus& s) {
  matched_.store(s.current_count);
  MatchSignal::instance().notify();
  spdlog::debug("{}: writer matched {} reader(s)", topic_, s.current_count);
}

void WriterListener::on_offered_incompatible_qos(fdds::DataWriter* w,
                                                 const fdds::OfferedIncompatibleQosStatus& s) {
  ++incompatible_;
  if (named_by_directory(peers, topic_, w)) {
    // The directory has named both ends already (peer_directory.hpp).
    spdlog::debug("{}: {} incompatible reader(s), last on {}", topic_, s.total_count,
                  policy_name(s.last_policy_id));
    return;
  }
  spdlog::error(
      "QoS MISMATCH on {}: a reader requested a {} policy this writer does not offer; no data "
      "flows between them ({} incompatible reader(s) so far)",
      topic_, policy_name(s.last_policy_id), s.total_count);
}

void WriterListener::on_offered_deadline_missed(fdds::DataWriter*,
                                                const fdds::OfferedDeadlineMissedStatus& s) {
  deadline_missed_.store(static_cast<std::uint64_t>(s.total_count));
}

void ReaderListenerBase::on_subscription_matched(fdds::DataReader*,
                                                 const fdds::SubscriptionMatchedStatus& s) {
  matched_.store(s.current_count);
  MatchSignal::instance().notify();
  spdlog::debug("{}: reader matched {} writer(s)", topic_, s.current_count);
}

void ReaderListenerBase::on_requested_incompatible_qos(
    fdds::DataReader* r, const fdds::RequestedIncompatibleQosStatus& s) {
  if (named_by_directory(peers, topic_, r)) {
    spdlog::debug("{}: {} incompatible writer(s), last on {}", topic_, s.total_count,
                  policy_name(s.last_policy_id));
    return;
  }
  spdlog::error(
      "QoS MISMATCH on {}: a writer does not offer the {} policy this reader requests; no data "
      "flows between them ({} incompatible writer(s) so far)",
      topic_, policy_name(s.last_policy_id), s.total_count);
}

void ReaderListenerBase::on_requested_deadline_missed(
    fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) {
  deadline_missed_.store(static_cast<std::uint64_t>(s.total_count));
}

void ReaderListenerBase::on_liveliness_changed(fdds::DataReader*,
                                               const fdds::LivelinessChangedStatus& s) {
  alive_.store(s.alive_count);
  std::function<void(const LivelinessEvent&)> fn;
  {
    std::lock_guard<std::mutex> lock(liveliness_mutex_);
    fn = on_liveliness_;
  }
  if (fn) {
    if (s.alive_count_change > 0) {
      fn({s.last_publication_handle, true});
    }
    if (s.not_alive_count_change > 0) {
      fn({s.last_publication_handle, false});
    }
  }
}

void ReaderListenerBase::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) {
  lost_.store(static_cast<std::uint64_t>(s.total_count));
}

}  // namespace coop::dds::detail

namespace coop::dds {

runtime::QosSettings default_qos_settings() {
  const char* env = std::getenv("COOP_QOS");
  if (env == nullptr || *env == '\0') {
    return {};
  }
  try {
    return runtime::resolve_qos_settings(runtime::parse_qos_settings(env));
  } catch (const runtime::QosSettingsError& e) {
    throw DdsError(std::string("COOP_QOS='") + env + "': " + e.what());
  }
}

runtime::QosSettings Participant::qos_settings() const {
  return qos_settings_ ? *qos_settings_ : default_qos_settings();
}

}  // namespace coop::dds
