/// @file
/// One DomainParticipant per process, created from a named profile of coop's XML profiles file.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "coop/dds/peer_directory.hpp"
#include "coop/dds/topics.hpp"
#include "coop/runtime/qos_settings.hpp"

namespace coop::dds {

using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

/// Any failure to set up DDS entities; the message names what failed and why.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The default participant profile: shared memory + UDPv4 on 127.0.0.1, builtin transports off.
inline constexpr const char* kDefaultProfile = "coop_local";

/// The participant profile of a team spread over several hosts (README "Several hosts"): a
/// discovery CLIENT of the Fast DDS discovery servers in $COOP_DISCOVERY_SERVERS, UDPv4 restricted
/// to 127.0.0.1 and this host's address $COOP_INTERFACE, shared memory for peers on this host,
/// builtin transports off. The XML profile holds everything else; the two addresses are added
/// in code (they differ per host).
inline constexpr const char* kHostsProfile = "coop_hosts";
/// Environment of the coop_hosts profile: "ADDR:PORT;ADDR:PORT" (entry k = server id k, as in
/// Fast DDS's ROS_DISCOVERY_SERVER; an empty entry skips an id) and this host's IPv4 address.
inline constexpr const char* kDiscoveryServersEnv = "COOP_DISCOVERY_SERVERS";
inline constexpr const char* kInterfaceEnv = "COOP_INTERFACE";
/// The host name a participant announces (property `coop.host`, named in QoS MISMATCH lines):
/// `coopctl host --name H` sets it for the processes it starts; default: gethostname().
inline constexpr const char* kHostEnv = "COOP_HOST";
/// Default port of a discovery server (`fastdds discovery`'s).
inline constexpr int kDefaultDiscoveryPort = 11811;

/// One Fast DDS discovery server: id (its GUID prefix 44.53.<id>.5f.45.50.52.4f.53.49.4d.41, as
/// `fastdds discovery -i ID` uses), IPv4 address and UDP port.
struct DiscoveryServer {
  int id = 0;
  std::string address;
  int port = kDefaultDiscoveryPort;
};

/// Parses "ADDR[:PORT];ADDR[:PORT]..." (spaces ignored, port default 11811). Throws DdsError
/// naming the bad entry: not an IPv4 address, port outside 1..65535, no server at all, more than
/// 8 entries (Fast DDS's default server prefixes are defined for ids below 256; 8 is plenty).
std::vector<DiscoveryServer> parse_discovery_servers(const std::string& text);
/// The same list written back ("10.0.0.1:11811;10.0.0.2:11811"), empty ids as empty entries.
std::string format_discovery_servers(const std::vector<DiscoveryServer>& servers);
/// True for a dotted-quad IPv4 unicast address (not 0.0.0.0, multicast or broadcast).
bool is_ipv4_unicast(const std::string& address);

/// The profiles file: $COOP_PROFILES_FILE if set, else the one shipped in the source tree.
std::string default_profiles_file();
/// The participant profile: $COOP_PROFILE if set, else kDefaultProfile.
std::string default_profile();
/// The endpoint QoS settings of participants that were given none: $COOP_QOS parsed and resolved
/// (empty when unset). Throws DdsError naming COOP_QOS when it does not parse.
runtime::QosSettings default_qos_settings();

/// A generated type support whose getKey() is serialized. fastddsgen's getKey() (Fast DDS 2.9)
/// serializes the key into a buffer and hashes it with an MD5 state that are members of the
/// type support, which every writer and reader of the topic in this participant share: a writer
/// computing its sample's key while the receive thread computes an incoming one's corrupt each
/// other's instance handle. Each corrupted handle is a spurious instance, and once a keyed
/// reader's instances reach its max_instances it refuses new ones ("History has reached the
/// maximum number of instances", logged every few tens of seconds by lockstep agents, which both
/// write and read coop/sim/step_done).
template <class PubSub>
class KeyLocked final : public PubSub {
 public:
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override {
    std::lock_guard<std::mutex> lock(key_mutex_);
    return PubSub::getKey(data, handle, force_md5);
  }

 private:
  std::mutex key_mutex_;
};

struct ParticipantOptions {
  int domain = 0;
  std::string profile;        ///< participant profile name; empty = default_profile()
  std::string profiles_file;  ///< XML file; empty = default_profiles_file()
  std::string name;           ///< participant name shown in discovery tools
  /// coop_hosts only: a discovery SUPER_CLIENT rather than a CLIENT. A client learns only of the
  /// endpoints that match its own; a super client learns of every endpoint the servers know, for
  /// observers of the whole graph (coopctl scale's match counts). It costs the servers one more
  /// full copy of the discovery data, so agents stay plain clients.
  bool discovery_super_client = false;
};

/// Owns the process's DomainParticipant, one Publisher, one Subscriber and the topics.
/// Writers and readers must be destroyed before it (declare them after it).
class Participant {
 public:
  /// Loads the profiles file and creates the participant from the named profile. Throws
  /// DdsError if the file is missing or malformed, the profile is unknown, or creation fails.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The Topic for `def`, created (and its type registered) on first use.
  template <class T, class PubSub>
  eprosima::fastdds::dds::Topic* topic(const TopicDef<T, PubSub>& def) {
    return topic_impl(
        def.info,
        +[]() -> eprosima::fastdds::dds::TopicDataType* { return new KeyLocked<PubSub>(); });
  }

  eprosima::fastdds::dds::DomainParticipant* raw() { return participant_; }
  /// The other participants and their endpoints, as discovery reports them; logs a QoS or type
  /// mismatch naming both ends (peer_directory.hpp). It is this participant's listener: hand
  /// other discovery listeners to peers().forward_to() rather than replacing it.
  PeerDirectory& peers() { return *peers_; }
  eprosima::fastdds::dds::Publisher* publisher() { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }
  const std::string& name() const { return name_; }
  const std::string& profile() const { return profile_; }
  const std::string& profiles_file() const { return profiles_file_; }
  int domain() const { return domain_; }
  /// The RTPS participant id this process claimed (-1: left to Fast DDS). See claim_participant_id.
  int participant_id() const { return participant_id_; }

  /// Endpoint profile variant: with suffix "_lockstep", a topic whose table profile is X uses
  /// X_lockstep when the XML defines it (both ends of a lockstep run set the same suffix).
  void set_endpoint_profile_suffix(std::string suffix) { endpoint_suffix_ = std::move(suffix); }
  const std::string& endpoint_profile_suffix() const { return endpoint_suffix_; }
  /// Wall time (header clock, runtime::wall_time_ns) when this participant was created: a
  /// lockstep reader drops the periodic samples written before it (a restarted process is
  /// handed its writers' transient-local history; see Reader).
  std::int64_t created_wall_ns() const { return created_wall_ns_; }
  /// Started as a restart into a running team (runtime::rejoining(), read at construction):
  /// its lockstep readers of periodic data are volatile (reader_qos).
  bool rejoining() const { return rejoining_; }

  /// QoS settings applied over the endpoint profiles by every Writer/Reader created after this
  /// call (coop/runtime/qos_settings.hpp; the preset is expanded here; throws
  /// runtime::QosSettingsError for an invalid one). Every process of a team must use the same.
  /// Until set, the endpoints use default_qos_settings() ($COOP_QOS).
  void set_qos_settings(const runtime::QosSettings& settings) {
    qos_settings_ = runtime::resolve_qos_settings(settings);
  }
  /// The settings in force: set_qos_settings's, else default_qos_settings().
  runtime::QosSettings qos_settings() const;

 private:
  eprosima::fastdds::dds::Topic* topic_impl(const TopicInfo& info,
                                            eprosima::fastdds::dds::TopicDataType* (*make_type)());
  void release_id();

  std::string name_;
  std::string profile_;
  std::string profiles_file_;
  int domain_ = 0;
  bool super_client_ = false;
  int participant_id_ = -1;
  int id_lock_fd_ = -1;
  std::string endpoint_suffix_;
  std::int64_t created_wall_ns_ = 0;
  bool rejoining_ = false;
  std::optional<runtime::QosSettings> qos_settings_;
  std::unique_ptr<PeerDirectory> peers_;  // outlives participant_, which calls it
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// A participant id (which fixes the participant's unicast ports and shared-memory port
/// names) that no live process on this machine holds. Fast DDS alone hands a restarted process
/// the lowest free id, i.e. the ports of the process it has just replaced, before the peers
/// noticed that death; peers that had marked those shared-memory ports dead then may never
/// deliver to it again (seen with Fast DDS 2.9 after kill -9). The claim is an flock on
/// `<shm_dir>/coop_participant_d<domain>_<id>.lock`, released when the process exits (even by
/// SIGKILL); an id is also skipped while a live process holds the lock of
/// `<shm_dir>/fastrtps_port<P>` for either of its unicast ports P (a participant that did not
/// claim its id here). Among the free ids the least recently used is taken (lock files are
/// touched on claim and release), so a dead or stopped process's id, and with it the port files
/// it left, is handed out again only after every other id of the domain: its next owner reuses
/// those port files and the peers follow (shm_reclaim.hpp; measured over 300 kills by
/// tests/integration/shm_kill_campaign). With
/// COOP_SHM_RECLAIM=0 every id whose port files exist is skipped instead (the behaviour before
/// the reclaim: 120 kills exhaust a domain). `*lock_fd` receives the descriptor to keep open.
/// Returns -1 (and lets Fast DDS choose) when no id in 0..119 is free or the directory is not
/// writable.
int claim_participant_id(int domain, const std::string& shm_dir, int* lock_fd);
/// Gives a claimed id back (marks it recently used and closes `lock_fd`; -1 is a no-op).
void release_participant_id(int lock_fd);

/// Routes Fast DDS's own log (warnings and errors) into spdlog, once per process.
void route_fastdds_log_to_spdlog();

/// True if `text` holds one of the lines Fast DDS 2.9 logs when a shared-memory port's mutex was
/// left locked (a process killed inside a push or a pop, README "Faults"): "Interprocess mutex
/// timeout ..." or "... the port is marked as not ok". Agents explain the first one they log;
/// the kill tests tell this stall from a fault of coop's by it.
bool is_shm_mutex_stall(const std::string& text);

/// Called at most once per process, on Fast DDS's logging thread, when that log shows its
/// shared-memory transport stuck for good: a port's listener on a buffer whose segment is gone,
/// which Fast DDS 2.9 retries forever (shm_reclaim.hpp). Nothing reaches the process over shared
/// memory any more; AgentRunner then stops the agent with exit code kExitShmStuck, so that a
/// restart policy gives it a fresh participant id and port. Pass an empty function to remove the
/// handler.
void set_shm_wedge_handler(std::function<void()> handler);

/// Exit code of an agent whose shared-memory transport got stuck (set_shm_wedge_handler):
/// EX_TEMPFAIL, "try again". A restart gets it a fresh participant id and port, so a launcher
/// restarts a restartable process that exits with it even during the team's start-up, where any
/// other non-zero exit is a start-up failure that ends the run.
inline constexpr int kExitShmStuck = 75;

}  // namespace coop::dds
