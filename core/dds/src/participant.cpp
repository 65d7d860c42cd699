#include "coop/dds/participant.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>

#include "coop/dds/shm_reclaim.hpp"
#include "coop/dds/shm_unicast.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/rejoin.hpp"

#ifndef COOP_SOURCE_PROFILES_FILE
#error "COOP_SOURCE_PROFILES_FILE must be defined by the build"
#endif

namespace coop::dds {

namespace fdds = eprosima::fastdds::dds;

std::string default_profiles_file() {
  if (const char* env = std::getenv("COOP_PROFILES_FILE"); env != nullptr && *env != '\0') {
    return env;
  }
  return COOP_SOURCE_PROFILES_FILE;
}

std::string default_profile() {
  if (const char* env = std::getenv("COOP_PROFILE"); env != nullptr && *env != '\0') {
    return env;
  }
  return kDefaultProfile;
}

bool is_ipv4_unicast(const std::string& address) {
  in_addr addr{};
  if (::inet_pton(AF_INET, address.c_str(), &addr) != 1) {
    return false;
  }
  const std::uint32_t a = ntohl(addr.s_addr);
  return a != 0 && (a >> 28) != 0xE && a != 0xFFFFFFFFu;
}

std::vector<DiscoveryServer> parse_discovery_servers(const std::string& text) {
  std::vector<DiscoveryServer> servers;
  std::string compact;
  for (char c : text) {
    if (c != ' ' && c != '\t') compact += c;
  }
  int id = 0;
  std::size_t begin = 0;
  while (begin <= compact.size()) {
    const std::size_t end = std::min(compact.find(';', begin), compact.size());
    const std::string entry = compact.substr(begin, end - begin);
    if (!entry.empty()) {
      DiscoveryServer server;
      server.id = id;
      const std::size_t colon = entry.find(':');
      server.address = entry.substr(0, colon);
      if (colon != std::string::npos) {
        const std::string port = entry.substr(colon + 1);
        const bool digits =
            !port.empty() && port.size() <= 5 &&
            std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
        server.port = digits ? std::stoi(port) : -1;
        if (server.port < 1 || server.port > 65535) {
          throw DdsError("discovery server '" + entry + "': port must be in 1..65535");
        }
      }
      if (!is_ipv4_unicast(server.address)) {
        throw DdsError("discovery server '" + entry +
                       "': not an IPv4 unicast address (ADDR[:PORT], e.g. 10.0.0.1:11811)");
      }
      servers.push_back(server);
    }
    ++id;
    begin = end + 1;
  }
  if (servers.empty()) {
    throw DdsError("no discovery server in '" + text + "' (expected ADDR[:PORT];ADDR[:PORT])");
  }
  if (id > 8) {
    throw DdsError("at most 8 discovery servers, not " + std::to_string(id) + " in '" + text + "'");
  }
  return servers;
}

std::string format_discovery_servers(const std::vector<DiscoveryServer>& servers) {
  std::string out;
  int next = 0;
  for (const auto& server : servers) {
    for (; next < server.id; ++next) out += next == 0 ? "" : ";";
    out += (next == 0 ? "" : ";") + server.address + ":" + std::to_string(server.port);
    next = server.id + 1;
  }
  return out;
}

namespace {

/// Set once a participant of this process runs on the coop_hosts profile.
std::atomic<bool> g_hosts_mode{false};

std::mutex g_wedge_mutex;
std::function<void()> g_wedge_handler;
std::atomic<bool> g_wedge_seen{false};
std::atomic<bool> g_stall_explained{false};

/// The coop_hosts profile's per-host part: discovery CLIENT (or SUPER_CLIENT) of every server of
/// $COOP_DISCOVERY_SERVERS, and each UDPv4 transport of the profile restricted to 127.0.0.1 plus
/// $COOP_INTERFACE (copies: the descriptors belong to the XML profile). Shared memory and the
/// rest of the profile are kept as the XML says.
void apply_hosts_profile(fdds::DomainParticipantQos& qos, const std::string& profile,
                         bool super_client) {
  namespace rtps = eprosima::fastrtps::rtps;
  const char* servers_env = std::getenv(kDiscoveryServersEnv);
  const char* interface_env = std::getenv(kInterfaceEnv);
  if (servers_env == nullptr || *servers_env == '\0') {
    throw DdsError("participant profile '" + profile + "' needs the discovery servers in $" +
                   kDiscoveryServersEnv + " (ADDR:PORT;ADDR:PORT)");
  }
  if (interface_env == nullptr || !is_ipv4_unicast(interface_env)) {
    throw DdsError("participant profile '" + profile + "' needs this host's IPv4 address in $" +
                   kInterfaceEnv +
                   (interface_env == nullptr
                        ? std::string(" (unset)")
                        : " (not an IPv4 unicast address: '" + std::string(interface_env) + "')"));
  }
  const std::string address = interface_env;
  const auto servers = parse_discovery_servers(servers_env);
  bool udp = false;
  for (auto& transport : qos.transport().user_transports) {
    const auto* descriptor =
        dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(transport.get());
    if (descriptor == nullptr) {
      continue;
    }
    auto copy = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*descriptor);
    copy->interfaceWhiteList = {"127.0.0.1"};
    if (address != "127.0.0.1") {
      copy->interfaceWhiteList.push_back(address);
    }
    transport = copy;
    udp = true;
  }
  if (!udp) {
    throw DdsError("participant profile '" + profile +
                   "' has no UDPv4 transport: the discovery servers cannot be reached");
  }
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol =
      super_client ? rtps::DiscoveryProtocol_t::SUPER_CLIENT : rtps::DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers.clear();
  for (const auto& server : servers) {
    rtps::RemoteServerAttributes remote;
    if (!rtps::get_server_client_default_guidPrefix(server.id, remote.guidPrefix)) {
      throw DdsError("no default GUID prefix for discovery server id " + std::to_string(server.id));
    }
    rtps::Locator_t locator;
    locator.kind = LOCATOR_KIND_UDPv4;
    rtps::IPLocator::setIPv4(locator, server.address);
    locator.port = static_cast<std::uint32_t>(server.port);
    remote.metatrafficUnicastLocatorList.push_back(locator);
    discovery.m_DiscoveryServers.push_back(remote);
  }
  // Every host on this one machine (the servers and clients on 127.0.0.1, e.g. `coopctl scale
  // --discovery server`): user data over shared memory only, so that each sample is sent once
  // rather than once per transport, and discovery unicast over UDPv4 on 127.0.0.1, which the
  // servers (UDP only) reach.
  auto& wire = qos.wire_protocol();
  const auto shm = address == "127.0.0.1" ? shm_unicast_locators(qos, false)
                                          : eprosima::fastdds::rtps::LocatorList{};
  if (!shm.empty() && wire.default_unicast_locator_list.empty() &&
      wire.builtin.metatrafficUnicastLocatorList.empty()) {
    rtps::Locator_t meta;
    meta.kind = LOCATOR_KIND_UDPv4;
    rtps::IPLocator::setIPv4(meta, 127, 0, 0, 1);
    meta.port = 0;
    wire.builtin.metatrafficUnicastLocatorList.push_back(meta);
    wire.default_unicast_locator_list = shm;
  }
  g_hosts_mode.store(true);
  spdlog::debug("participant profile '{}': discovery {} of {}, UDPv4 on 127.0.0.1 and {}", profile,
                super_client ? "super client" : "client", format_discovery_servers(servers),
                address);
}

}  // namespace

int claim_participant_id(int domain, const std::string& shm_dir, int* lock_fd) {
  *lock_fd = -1;
  const bool reuse_dead_ports = shm_reclaim_enabled();  // see shm_reclaim.hpp
  // Fast DDS's default port mapping: PB 7400, DG 250, PG 2, unicast offsets d1 = 10 (discovery)
  // and d3 = 11 (user data). Ids above 119 would run into the next domain's ports, and on the
  // highest domains the ports must stay below 65536 (domain 232: ids 0..62).
  const int kMaxId = std::min(119, (65535 - 11 - (7400 + 250 * domain)) / 2);
  const auto exists = [](const std::string& path) {
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0;
  };
  const auto lock_path = [&](int id) {
    return shm_dir + "/coop_participant_d" + std::to_string(domain) + "_" + std::to_string(id) +
           ".lock";
  };
  // Least recently used first: a lock file is touched when claimed and when released, so an id
  // that a process gave up a moment ago (whose ports a peer may still hold) comes last.
  // Ids whose ports a live process maps come after all others (shm_reclaim.hpp): their dead
  // owner's port must be reused as it is, stale descriptors and all.
  const int base = 7400 + 250 * domain;
  const std::set<int> mapped = reuse_dead_ports ? mapped_shm_ports(shm_dir) : std::set<int>{};
  const auto ports_of = [&](int id) {
    return std::array<int, 2>{base + 10 + 2 * id, base + 11 + 2 * id};
  };
  std::vector<std::tuple<bool, std::int64_t, int>> order;
  for (int id = 0; id <= kMaxId; ++id) {
    struct stat st {};
    const std::int64_t used =
        ::stat(lock_path(id).c_str(), &st) == 0
            ? static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec
            : -1;
    const auto ports = ports_of(id);
    order.emplace_back(mapped.count(ports[0]) + mapped.count(ports[1]) > 0, used, id);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [peer_mapped, used, id] : order) {
    const auto taken = [&](int port) {
      return reuse_dead_ports ? !shm_port_free(shm_dir, port)
                              : exists(shm_dir + "/fastrtps_port" + std::to_string(port));
    };
    const auto ports = ports_of(id);
    if (taken(ports[0]) || taken(ports[1])) {
      continue;  // ports held by a live participant (or, without reuse, left by a dead one)
    }
    const std::string path = lock_path(id);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) {
      spdlog::debug("cannot open {}: participant id left to Fast DDS", path);
      return -1;
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      continue;  // a live coop process holds it
    }
    ::futimens(fd, nullptr);
    *lock_fd = fd;
    if (reuse_dead_ports && !peer_mapped) {
      // Ours now, its owner dead, nobody maps its ports: a fresh port instead of a queue that may
      // hold descriptors of buffers gone with their writers.
      for (const int port : ports) {
        if (remove_shm_port(shm_dir, port) > 0) {
          spdlog::debug("participant id {}: removed the dead owner's port {} (unmapped)", id, port);
        }
      }
    }
    return id;
  }
  spdlog::warn("no free participant id on domain {} ({}): leaving the choice to Fast DDS", domain,
               reuse_dead_ports ? "all " + std::to_string(kMaxId + 1) + " held by live participants"
                                : "held, or their ports left by dead processes while "
                                  "COOP_SHM_RECLAIM=0; try 'fastdds shm clean'");
  return -1;
}

void release_participant_id(int lock_fd) {
  if (lock_fd >= 0) {
    ::futimens(lock_fd, nullptr);  // recently used: handed out last
    ::close(lock_fd);
  }
}

namespace {
std::string host_name() {
  if (const char* env = std::getenv(kHostEnv); env != nullptr && *env != '\0') {
    return env;
  }
  char buf[256] = {};
  return gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string("unknown");
}
}  // namespace

Participant::Participant(const ParticipantOptions& options)
    : name_(options.name),
      profile_(options.profile.empty() ? default_profile() : options.profile),
      profiles_file_(options.profiles_file.empty() ? default_profiles_file()
                                                   : options.profiles_file),
      domain_(options.domain),
      super_client_(options.discovery_super_client),
      created_wall_ns_(runtime::wall_time_ns()),
      rejoining_(runtime::rejoining()) {
  if (domain_ < 0 || domain_ > 232) {
    throw DdsError("domain " + std::to_string(domain_) + " is outside 0..232");
  }
  struct stat st {};
  if (stat(profiles_file_.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    throw DdsError("profiles file '" + profiles_file_ + "' not found");
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles_file_) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("profiles file '" + profiles_file_ + "' could not be parsed");
  }
  // Start from the named profile (never from a copy of PARTICIPANT_QOS_DEFAULT, which would
  // bypass the XML and use the builtin transports on every interface).
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile_, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("participant profile '" + profile_ + "' not found in '" + profiles_file_ + "'");
  }
  if (qos.transport().use_builtin_transports) {
    spdlog::warn(
        "participant profile '{}' enables Fast DDS's builtin transports: traffic may "
        "leave this machine",
        profile_);
  }
  if (profile_ == kHostsProfile) {
    apply_hosts_profile(qos, profile_, super_client_);
  }
  if (apply_unicast_property(qos, profile_)) {
    spdlog::debug("profile '{}': unicast over shared memory only ({}=shm)", profile_,
                  kUnicastProperty);
  }
  if (!name_.empty()) {
    qos.name(name_);
  }
  if (qos.wire_protocol().participant_id < 0) {
    participant_id_ = claim_participant_id(domain_, "/dev/shm", &id_lock_fd_);
    qos.wire_protocol().participant_id = participant_id_;
  } else {
    participant_id_ = qos.wire_protocol().participant_id;
  }
  // Who this is, for the other ends' QoS MISMATCH lines (peer_directory.hpp).
  qos.properties().properties().emplace_back("coop.pid", std::to_string(getpid()), true);
  qos.properties().properties().emplace_back("coop.host", host_name(), true);
  peers_ = std::make_unique<PeerDirectory>(name_.empty() ? std::string("unnamed") : name_);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_), qos,
                                             peers_.get(), fdds::StatusMask::none());
  if (participant_ == nullptr) {
    release_id();
    throw DdsError("cannot create a participant on domain " + std::to_string(domain_) +
                   " with profile '" + profile_ + "'");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    release_id();
    throw DdsError("cannot create the publisher/subscriber");
  }
  spdlog::debug("participant '{}' (id {}) on domain {} with profile '{}' from {}", name_,
                participant_id_, domain_, profile_, profiles_file_);
}

void Participant::release_id() {
  release_participant_id(id_lock_fd_);
  id_lock_fd_ = -1;
}

Participant::~Participant() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  release_id();
}

fdds::Topic* Participant::topic_impl(const TopicInfo& info, fdds::TopicDataType* (*make_type)()) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string name(info.name);
  if (auto it = topics_.find(name); it != topics_.end()) {
    return it->second;
  }
  fdds::TypeSupport type(make_type());
  const std::string type_name = type.get_type_name();
  if (participant_->find_type(type_name).empty()) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register type " + type_name);
    }
  }
  fdds::Topic* topic = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw DdsError("cannot create topic " + name + " of type " + type_name);
  }
  topics_.emplace(name, topic);
  return topic;
}

namespace {

class SpdlogConsumer : public eprosima::fastdds::dds::LogConsumer {
 public:
  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
    using Kind = eprosima::fastdds::dds::Log::Kind;
    auto level = entry.kind == Kind::Error     ? spdlog::level::err
                 : entry.kind == Kind::Warning ? spdlog::level::warn
                                               : spdlog::level::debug;
    // Known-benign warnings, demoted to debug so that real ones stand out: samples still in
    // flight when a peer deletes its readers at shutdown; no MAC address inside a network
    // namespace (Fast DDS then derives its GUID prefix from the IP); a shared-memory buffer
    // recycled before a peer read it during the start-up discovery burst (discovery traffic is
    // reliable and resent; the process tests check that no stream sample goes missing); a reader
    // whose resource limits exceed what one matched writer can use (it sizes per writer).
    static const char* const kBenign[] = {"NO readers are listening", "Cannot get MAC addresses",
                                          "Buffer is being invalidated",
                                          "was configured to have a large history"};
    for (const char* benign : kBenign) {
      if (entry.message.find(benign) != std::string::npos) {
        level = spdlog::level::debug;
      }
    }
    // coop_hosts: Fast DDS sends every datagram through each whitelisted interface's socket; the
    // one bound to 127.0.0.1 cannot reach another host (EINVAL) while the host address's does.
    // Both discovery servers announce every endpoint, so the second announcement of a reader is
    // an update of a known one.
    if (g_hosts_mode.load() &&
        ((entry.message == "Invalid argument" && entry.context.category != nullptr &&
          std::string(entry.context.category) == "RTPS_MSG_OUT") ||
         entry.message.find("Attempting to add existing") != std::string::npos)) {
      level = spdlog::level::trace;
    }
    const char* category = entry.context.category ? entry.context.category : "";
    // Detected whatever the log level: an agent run with --log-level error must still stop.
    const bool wedge = std::strcmp(category, "RTPS_MSG_OUT") == 0 &&
                       entry.message.find("Error receiving data: No such file or directory") !=
                           std::string::npos &&
                       !g_wedge_seen.exchange(true);
    if (wedge) {
      spdlog::error(
          "a shared-memory port of this process is stuck on a buffer whose segment is gone (Fast "
          "DDS 2.9 does not skip it): nothing more reaches it over shared memory. An agent stops "
          "(exit code {}) so that its restart gets a fresh participant id and port; 'fastdds shm "
          "clean' while no team runs removes such ports",
          kExitShmStuck);
      std::lock_guard<std::mutex> lock(g_wedge_mutex);
      if (g_wedge_handler) g_wedge_handler();
    }
    // A kill -9 inside a shared-memory push or pop (README "Faults"): what Fast DDS's own lines
    // for it mean, said once per process.
    if (is_shm_mutex_stall(entry.message) && !g_stall_explained.exchange(true)) {
      spdlog::warn(
          "a shared-memory port's mutex was left locked, most likely by a process killed inside a "
          "push or a pop (Fast DDS 2.9): each push into that port waits 1 s for it until Fast DDS "
          "marks the port not ok and regenerates it, seen to take 1-5 s; samples through it are "
          "late meanwhile (README \"Faults\")");
    }
    if (!spdlog::default_logger_raw()->should_log(level)) {
      return;  // not logged anyway: neither counted nor remembered
    }
    std::uint64_t left_out = 0;
    if (!repeats_.admit(std::string(category) + ' ' + entry.message,
                        runtime::RepeatLimiter::Clock::now(), &left_out)) {
      return;
    }
    if (left_out > 0) {
      spdlog::log(level,
                  "[fastdds {}] {} (and {} more like it in the last 10 s or more, not logged)",
                  category, entry.message, left_out);
    } else {
      spdlog::log(level, "[fastdds {}] {}", category, entry.message);
    }
  }

 private:
  runtime::RepeatLimiter repeats_;
};

}  // namespace

void set_shm_wedge_handler(std::function<void()> handler) {
  std::lock_guard<std::mutex> lock(g_wedge_mutex);
  g_wedge_handler = std::move(handler);
}

bool is_shm_mutex_stall(const std::string& text) {
  return text.find("Interprocess mutex timeout") != std::string::npos ||
         text.find("the port is marked as not ok") != std::string::npos;
}

void route_fastdds_log_to_spdlog() {
  static std::once_flag once;
  std::call_once(once, [] {
    using eprosima::fastdds::dds::Log;
    Log::ClearConsumers();
    Log::RegisterConsumer(std::make_unique<SpdlogConsumer>());
    Log::SetVerbosity(Log::Warning);
  });
}

}  // namespace coop::dds
