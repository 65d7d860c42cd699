#include "coop/dds/peer_directory.hpp"

#include <sstream>
#include <vector>

#include <spdlog/spdlog.h>

namespace coop::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

template <class Guid>
std::string text_of(const Guid& g) {
  std::ostringstream s;
  s << g;
  return s.str();
}

double seconds(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) {
    return -1.0;
  }
  return static_cast<double>(d.seconds) + static_cast<double>(d.nanosec) * 1e-9;
}

/// DataWriterQos / DataReaderQos (accessors).
template <class Qos>
runtime::EndpointQos matching_of(const Qos& q) {
  runtime::EndpointQos e;
  e.reliable = q.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS;
  e.durability = static_cast<int>(q.durability().kind);
  e.exclusive = q.ownership().kind == fdds::EXCLUSIVE_OWNERSHIP_QOS;
  e.liveliness = static_cast<int>(q.liveliness().kind);
  e.lease_s = seconds(q.liveliness().lease_duration);
  e.deadline_s = seconds(q.deadline().period);
  return e;
}

/// WriterQos / ReaderQos of discovered endpoints (members).
template <class ProxyQos>
runtime::EndpointQos matching_of_proxy(const ProxyQos& q) {
  runtime::EndpointQos e;
  e.reliable = q.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
  e.durability = static_cast<int>(q.m_durability.kind);
  e.exclusive = q.m_ownership.kind == fdds::EXCLUSIVE_OWNERSHIP_QOS;
  e.liveliness = static_cast<int>(q.m_liveliness.kind);
  e.lease_s = seconds(q.m_liveliness.lease_duration);
  e.deadline_s = seconds(q.m_deadline.period);
  return e;
}

template <class ProxyData>
EndpointRecord record_of(const ProxyData& d, bool writer) {
  EndpointRecord e;
  e.topic = d.topicName().to_string();
  e.type = d.typeName().to_string();
  e.writer = writer;
  e.qos = matching_of_proxy(d.m_qos);
  e.participant = text_of(d.guid().guidPrefix);
  return e;
}

}  // namespace

std::string endpoint_key(const rtps::GUID_t& guid) { return text_of(guid); }

std::string participant_key(const rtps::GuidPrefix_t& prefix) { return text_of(prefix); }

runtime::EndpointQos matching_qos(const fdds::DataWriterQos& q) { return matching_of(q); }
runtime::EndpointQos matching_qos(const fdds::DataReaderQos& q) { return matching_of(q); }
runtime::EndpointQos matching_qos(const eprosima::fastrtps::WriterQos& q) {
  return matching_of_proxy(q);
}
runtime::EndpointQos matching_qos(const eprosima::fastrtps::ReaderQos& q) {
  return matching_of_proxy(q);
}

void PeerDirectory::on_participant_discovery(fdds::DomainParticipant* p,
                                             rtps::ParticipantDiscoveryInfo&& info) {
  const std::string prefix = text_of(info.info.m_guid.guidPrefix);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
      PeerInfo peer;
      peer.name = info.info.m_participantName.to_string();
      for (auto it = info.info.m_properties.begin(); it != info.info.m_properties.end(); ++it) {
        if (it->first() == "coop.pid") {
          peer.pid = it->second();
        } else if (it->first() == "coop.host") {
          peer.host = it->second();
        }
      }
      peers_[prefix] = std::move(peer);
    } else {
      peers_.erase(prefix);
      for (auto it = remote_.begin(); it != remote_.end();) {
        it = it->second.participant == prefix ? remote_.erase(it) : std::next(it);
      }
    }
  }
  if (auto* next = forward_.load()) {
    next->on_participant_discovery(p, std::move(info));
  }
}

void PeerDirectory::on_subscriber_discovery(fdds::DomainParticipant* p,
                                            rtps::ReaderDiscoveryInfo&& info) {
  update_remote(text_of(info.info.guid()), record_of(info.info, false),
                info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  if (auto* next = forward_.load()) {
    next->on_subscriber_discovery(p, std::move(info));
  }
}

void PeerDirectory::on_publisher_discovery(fdds::DomainParticipant* p,
                                           rtps::WriterDiscoveryInfo&& info) {
  update_remote(text_of(info.info.guid()), record_of(info.info, true),
                info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  if (auto* next = forward_.load()) {
    next->on_publisher_discovery(p, std::move(info));
  }
}

void PeerDirectory::update_remote(const std::string& guid, EndpointRecord e, bool removed) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (removed) {
    remote_.erase(guid);
    return;
  }
  const EndpointRecord& r = remote_[guid] = std::move(e);
  for (const auto& [local_guid, local] : local_) {
    check_locked(local_guid, local, guid, r);
  }
}

void PeerDirectory::add_local(const std::string& guid, EndpointRecord e) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (local_.count(guid) != 0) {
    return;
  }
  const EndpointRecord& l = local_[guid] = std::move(e);
  for (const auto& [remote_guid, remote] : remote_) {
    check_locked(guid, l, remote_guid, remote);
  }
  // This participant's own endpoints match each other too.
  for (const auto& [other_guid, other] : local_) {
    if (other_guid != guid) {
      check_locked(guid, l, other_guid, other);
    }
  }
}

void PeerDirectory::remove_local(const std::string& guid) {
  std::lock_guard<std::mutex> lock(mutex_);
  local_.erase(guid);
}

std::size_t PeerDirectory::reported_for(const std::string& guid) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t n = 0;
  for (const auto& [local, remote] : reported_) {
    n += local == guid || remote == guid ? 1 : 0;
  }
  return n;
}

std::uint64_t PeerDirectory::mismatches() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return mismatches_;
}

void PeerDirectory::forward_to(fdds::DomainParticipantListener* listener) {
  forward_.store(listener);
}

std::string describe_peer(const PeerInfo& p) {
  std::string out = "'" + (p.name.empty() ? std::string("unnamed") : p.name) + "'";
  if (!p.pid.empty() || !p.host.empty()) {
    out += " (";
    if (!p.pid.empty()) {
      out += "pid " + p.pid;
    }
    if (!p.host.empty()) {
      out += (p.pid.empty() ? "" : " ") + std::string("on host ") + p.host;
    }
    out += ")";
  }
  return out;
}

DirectorySnapshot PeerDirectory::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return DirectorySnapshot{peers_, remote_};
}

std::string PeerDirectory::describe_remote_locked(const std::string& prefix) const {
  const auto it = peers_.find(prefix);
  if (it == peers_.end()) {
    return "of an unnamed participant (" + prefix + ")";
  }
  return "of " + describe_peer(it->second);
}

void PeerDirectory::check_locked(const std::string& local_guid, const EndpointRecord& local,
                                 const std::string& remote_guid, const EndpointRecord& remote) {
  if (local.writer == remote.writer || local.topic != remote.topic) {
    return;
  }
  std::string what;
  const char* kind = "QoS";
  if (local.type != remote.type) {
    kind = "TYPE";
    what = "types: " + local.type + " here, " + remote.type + " there";
  } else {
    const EndpointRecord& w = local.writer ? local : remote;
    const EndpointRecord& r = local.writer ? remote : local;
    for (const std::string& c : runtime::qos_conflicts(w.qos, r.qos)) {
      what += (what.empty() ? "" : "; ") + c;
    }
    if (what.empty()) {
      return;  // the common case: nothing to build or remember
    }
  }
  // Said once: a local pair is checked from both of its ends.
  if (reported_.count({remote_guid, local_guid}) != 0 ||
      !reported_.emplace(local_guid, remote_guid).second) {
    return;
  }
  const std::string local_text =
      std::string("this ") + (local.writer ? "writer" : "reader") + " ('" + own_name_ + "')";
  const std::string remote_text =
      std::string("the ") + (remote.writer ? "writer " : "reader ") +
      (local.participant == remote.participant ? "of '" + own_name_ + "' (this participant too)"
                                               : describe_remote_locked(remote.participant));
  ++mismatches_;
  spdlog::error("{} MISMATCH on {}: {} and {}: {}; no data flows between them", kind, local.topic,
                local_text, remote_text, what);
}

}  // namespace coop::dds
