/// @file
/// One DomainParticipant per process, created from a named profile of coop's XML profiles file.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "coop/dds/topics.hpp"

namespace coop::dds {

using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

/// Any failure to set up DDS entities; the message names what failed and why.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The default participant profile: shared memory + UDPv4 on 127.0.0.1, builtin transports off.
inline constexpr const char* kDefaultProfile = "coop_local";

/// The profiles file: $COOP_PROFILES_FILE if set, else the one shipped in the source tree.
std::string default_profiles_file();
/// The participant profile: $COOP_PROFILE if set, else kDefaultProfile.
std::string default_profile();

struct ParticipantOptions {
  int domain = 0;
  std::string profile;        ///< participant profile name; empty = default_profile()
  std::string profiles_file;  ///< XML file; empty = default_profiles_file()
  std::string name;           ///< participant name shown in discovery tools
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
        def.info, +[]() -> eprosima::fastdds::dds::TopicDataType* { return new PubSub(); });
  }

  eprosima::fastdds::dds::DomainParticipant* raw() { return participant_; }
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

 private:
  eprosima::fastdds::dds::Topic* topic_impl(const TopicInfo& info,
                                            eprosima::fastdds::dds::TopicDataType* (*make_type)());
  void release_id();

  std::string name_;
  std::string profile_;
  std::string profiles_file_;
  int domain_ = 0;
  int participant_id_ = -1;
  int id_lock_fd_ = -1;
  std::string endpoint_suffix_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

/// A participant id (which fixes the participant's unicast ports and shared-memory port
/// names) that no live coop process on this machine holds and that no earlier process left
/// shared-memory ports for. Fast DDS alone hands a restarted process the ports of the process it
/// replaces; peers that had marked those shared-memory ports dead then may never deliver to it
/// again (seen with Fast DDS 2.9 after kill -9). The claim is an flock on
/// `<shm_dir>/coop_participant_d<domain>_<id>.lock`, released when the process exits (even by
/// SIGKILL); an id is also skipped while `<shm_dir>/fastrtps_port<P>` exists for either of its
/// unicast ports P (live or dead owner; `fastdds shm clean` removes the dead ones). Among the
/// free ids the least recently used is taken (lock files are touched on claim and release), so
/// a process that exits cleanly does not hand its ports straight to the next one either.
/// `*lock_fd` receives the descriptor to keep open. Returns -1 (and lets Fast DDS choose) when
/// no id in 0..119 is free or the directory is not writable.
int claim_participant_id(int domain, const std::string& shm_dir, int* lock_fd);
/// Gives a claimed id back (marks it recently used and closes `lock_fd`; -1 is a no-op).
void release_participant_id(int lock_fd);

/// Routes Fast DDS's own log (warnings and errors) into spdlog, once per process.
void route_fastdds_log_to_spdlog();

}  // namespace coop::dds
