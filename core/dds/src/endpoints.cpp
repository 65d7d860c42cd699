#include <spdlog/spdlog.h>

#include "coop/dds/reader.hpp"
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

std::string profile_of(const TopicInfo& info, const std::string& override_profile) {
  return override_profile.empty() ? std::string(info.qos) : override_profile;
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
  const double deadline = options.deadline_s.value_or(info.deadline_s);
  qos.deadline().period = to_duration(deadline);
  if (options.ownership_strength) {
    qos.ownership_strength().value = static_cast<uint32_t>(*options.ownership_strength);
  }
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
  const double deadline = options.deadline_s.value_or(info.deadline_s);
  qos.deadline().period = to_duration(deadline);
  return qos;
}

fdds::DataWriter* create_writer(Participant& participant, fdds::Topic* topic, const TopicInfo& info,
                                const WriterOptions& options, WriterListener* listener) {
  const fdds::DataWriterQos qos = writer_qos(participant, info, options);
  fdds::DataWriter* writer =
      participant.publisher()->create_datawriter(topic, qos, listener, fdds::StatusMask::all());
  if (writer == nullptr) {
    throw DdsError("cannot create a writer on " + std::string(info.name) + " with profile '" +
                   profile_of(info, options.qos_profile) + "'");
  }
  return writer;
}

fdds::DataReader* create_reader(Participant& participant, fdds::Topic* topic, const TopicInfo& info,
                                const ReaderOptions& options, ReaderListenerBase* listener) {
  const fdds::DataReaderQos qos = reader_qos(participant, info, options);
  fdds::DataReader* reader =
      participant.subscriber()->create_datareader(topic, qos, listener, fdds::StatusMask::all());
  if (reader == nullptr) {
    throw DdsError("cannot create a reader on " + std::string(info.name) + " with profile '" +
                   profile_of(info, options.qos_profile) + "'");
  }
  return reader;
}

void WriterListener::on_publication_matched(fdds::DataWriter*,
                                            const fdds::PublicationMatchedStatus& s) {
  matched_.store(s.current_count);
  spdlog::debug("{}: writer matched {} reader(s)", topic_, s.current_count);
}

void WriterListener::on_offered_incompatible_qos(fdds::DataWriter*,
                                                 const fdds::OfferedIncompatibleQosStatus& s) {
  ++incompatible_;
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
  spdlog::debug("{}: reader matched {} writer(s)", topic_, s.current_count);
}

void ReaderListenerBase::on_requested_incompatible_qos(
    fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& s) {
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
  if (on_liveliness) {
    if (s.alive_count_change > 0) {
      on_liveliness({s.last_publication_handle, true});
    }
    if (s.not_alive_count_change > 0) {
      on_liveliness({s.last_publication_handle, false});
    }
  }
}

void ReaderListenerBase::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) {
  lost_.store(static_cast<std::uint64_t>(s.total_count));
}

}  // namespace coop::dds::detail
