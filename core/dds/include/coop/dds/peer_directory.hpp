/// @file
/// What builtin discovery tells a participant about the others: their names (with pid and host)
/// and their endpoints' QoS. Fast DDS 2.9's incompatible-QoS statuses give a count and a policy
/// id, not the other end; this directory compares every remote endpoint with this participant's
/// own ones on the same topic as either side appears, and logs one line per incompatible pair
/// naming both ends and each failed policy with its requested and offered values:
///
///   QoS MISMATCH on coop/ugv/oa: this reader ('controller') and the writer of 'ugv_3' (pid
///   4242 on host b): liveliness lease: the reader requests 250 ms, the writer offers 500 ms;
///   no data flows between them
///
/// Also a same-topic pair of different types (which Fast DDS never matches and never reports):
/// "TYPE MISMATCH on <topic>: ...". Every Participant has one (Participant::peers()).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>

#include <fastdds/rtps/common/Guid.h>
#include <fastrtps/qos/ReaderQos.h>
#include <fastrtps/qos/WriterQos.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "coop/runtime/qos_match.hpp"

namespace coop::dds {

/// One DataWriter or DataReader as the directory keeps it.
struct EndpointRecord {
  std::string topic;
  std::string type;
  bool writer = false;
  runtime::EndpointQos qos;
  std::string participant;  ///< its participant's GUID prefix
};

/// The directory's key of an endpoint: its GUID as Fast DDS prints it.
std::string endpoint_key(const eprosima::fastrtps::rtps::GUID_t& guid);
/// The key of a participant: its GUID prefix as Fast DDS prints it.
std::string participant_key(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix);

/// The policies that decide a match, of a local endpoint's QoS or of a discovered one's.
runtime::EndpointQos matching_qos(const eprosima::fastdds::dds::DataWriterQos& q);
runtime::EndpointQos matching_qos(const eprosima::fastdds::dds::DataReaderQos& q);
runtime::EndpointQos matching_qos(const eprosima::fastrtps::WriterQos& q);
runtime::EndpointQos matching_qos(const eprosima::fastrtps::ReaderQos& q);

/// Who a participant is, from its discovery data (name; pid and host when it is coop's).
struct PeerInfo {
  std::string name;
  std::string pid;
  std::string host;
};

/// "'ugv_3' (pid 4242 on host b)", as the mismatch lines and `coopctl topic info` name them.
std::string describe_peer(const PeerInfo& p);

/// Everything discovery has reported so far.
struct DirectorySnapshot {
  std::map<std::string, PeerInfo> participants;  ///< GUID prefix -> who
  std::map<std::string, EndpointRecord> remote;  ///< endpoint GUID -> endpoint
};

class PeerDirectory : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// `own_name`: this participant's name, as the lines name it.
  explicit PeerDirectory(std::string own_name) : own_name_(std::move(own_name)) {}

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

  /// One of this participant's endpoints (discovery reports remote ones only): checked against
  /// every remote endpoint known now and every one discovered later, until remove_local. Adding
  /// it again changes nothing (a pair is logged once). The endpoints' incompatible-QoS
  /// callbacks add theirs first thing, since Fast DDS may call them from inside the creation.
  void add_local(const std::string& guid, EndpointRecord e);
  void remove_local(const std::string& guid);

  DirectorySnapshot snapshot() const;

  /// Incompatible pairs that involve local endpoint `guid` and were logged by name.
  std::size_t reported_for(const std::string& guid) const;
  /// Every incompatible pair (QoS or type) logged so far.
  std::uint64_t mismatches() const;

  /// Also hands every discovery callback to `listener` (after the directory's own work), e.g.
  /// coopctl scale's endpoint graph. Set it before the callbacks can come, and keep it alive
  /// for the participant's life; nullptr stops it.
  void forward_to(eprosima::fastdds::dds::DomainParticipantListener* listener);

 private:
  /// Checks one (local, remote) pair; logs and remembers it when incompatible. Mutex held.
  void check_locked(const std::string& local_guid, const EndpointRecord& local,
                    const std::string& remote_guid, const EndpointRecord& remote);
  std::string describe_remote_locked(const std::string& prefix) const;
  void update_remote(const std::string& guid, EndpointRecord e, bool removed);

  const std::string own_name_;
  mutable std::mutex mutex_;
  std::map<std::string, PeerInfo> peers_;                   ///< GUID prefix -> who
  std::map<std::string, EndpointRecord> remote_;            ///< endpoint GUID -> endpoint
  std::map<std::string, EndpointRecord> local_;             ///< endpoint GUID -> endpoint
  std::set<std::pair<std::string, std::string>> reported_;  ///< (local, remote) pairs logged
  std::uint64_t mismatches_ = 0;
  std::atomic<eprosima::fastdds::dds::DomainParticipantListener*> forward_{nullptr};
};

}  // namespace coop::dds
