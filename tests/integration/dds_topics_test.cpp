// In-process DDS tests (label dds): every topic of the table round-trips through its QoS
// profile with the typed Writer/Reader, headers are stamped, the default participant profile is
// the loopback-only one, and QoS mismatches are detected rather than silent.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/dds/log/Log.hpp>

#include "coop/dds/agent.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/shm_reclaim.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "support/eventually.hpp"
#include "support/process.hpp"
#include "support/shm_stall.hpp"

namespace coop::dds {
namespace {

using namespace std::chrono_literals;

using coop::testing::eventually;

class DdsTopics : public ::testing::Test {
 protected:
  DdsTopics() : participant_(ParticipantOptions{testing::unique_domain(), "", "", "topics_test"}) {}
  Participant participant_;
};

template <class T, class PS>
void round_trip(Participant& participant, const TopicDef<T, PS>& def) {
  SCOPED_TRACE(std::string(def.info.name));
  Reader<T> reader(participant, def);
  Writer<T> writer(participant, def);
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 1; })) << "no match";
  T sample;
  sample.header().sim_time_s(12.5);
  std::vector<T> got;
  // Volatile best-effort topics may drop a sample written during matching: retry a few times.
  for (int i = 0; i < 50 && got.empty(); ++i) {
    ASSERT_TRUE(writer.write(sample));
    eventually([&] { return reader.take(got) > 0; }, 100ms);
  }
  ASSERT_FALSE(got.empty());
  const auto& h = got.front().header();
  EXPECT_GE(h.seq(), 1u);
  EXPECT_EQ(h.sim_time_s(), 12.5);
  EXPECT_EQ(h.sender().to_string(), "topics_test");
  EXPECT_GT(h.wall_time_ns(), 0);
  // A sample written without an origin is its own origin.
  EXPECT_EQ(h.origin().wall_time_ns(), h.wall_time_ns());
  EXPECT_EQ(h.origin().seq(), h.seq());
}

TEST_F(DdsTopics, EveryTopicRoundTripsThroughItsProfile) {
#define COOP_ROUND_TRIP(id, name, type, idl, qos, rate, deadline, keyed) \
  round_trip(participant_, topics::id);
  COOP_TOPICS(COOP_ROUND_TRIP)
#undef COOP_ROUND_TRIP
}

/// Writes one sample for each of `n` keys (set_key(sample, k)) until the reader has taken every
/// key once (best-effort samples may drop while matching); returns the keys it took.
template <class T, class PS, class SetKey, class KeyOf>
std::set<std::string> instances_taken(Participant& participant, const TopicDef<T, PS>& def, int n,
                                      SetKey set_key, KeyOf key_of) {
  Reader<T> reader(participant, def);
  Writer<T> writer(participant, def);
  EXPECT_TRUE(eventually([&] { return writer.matched() >= 1; })) << "no match";
  std::set<std::string> keys;
  std::vector<T> got;
  for (int round = 0; round < 20 && static_cast<int>(keys.size()) < n; ++round) {
    for (int k = 0; k < n; ++k) {
      T sample;
      set_key(sample, k);
      if (keys.count(key_of(sample)) == 0) writer.write(sample);
    }
    eventually(
        [&] {
          got.clear();
          reader.take(got);
          for (const T& m : got) keys.insert(key_of(m));
          return static_cast<int>(keys.size()) >= n;
        },
        200ms);
  }
  return keys;
}

// Every keyed topic holds a whole team's instances: 64 UGVs, or the 70 agents of a lockstep team
// of 64. Fast DDS's default of 10 instances (the lockstep profile had it) made a lockstep team of
// more than 5 UGVs stall at start: the simulator never heard the 11th agent announce itself.
TEST_F(DdsTopics, KeyedTopicsHoldAWholeTeamOfInstances) {
  constexpr int kTeam = 70;
  const auto by_agent = [](auto& m, int k) { m.agent("agent_" + std::to_string(k)); };
  const auto agent_of = [](const auto& m) { return m.agent().to_string(); };
  const auto by_host = [](auto& m, int k) { m.host("host_" + std::to_string(k)); };
  const auto host_of = [](const auto& m) { return m.host().to_string(); };
  const auto by_robot = [](auto& m, int k) { m.robot_id(static_cast<std::uint32_t>(k + 1)); };
  const auto robot_of = [](const auto& m) { return std::to_string(m.robot_id()); };
  EXPECT_EQ(instances_taken(participant_, topics::kStepDone, kTeam, by_agent, agent_of).size(),
            static_cast<std::size_t>(kTeam));
  EXPECT_EQ(instances_taken(participant_, topics::kAgentStatus, kTeam, by_agent, agent_of).size(),
            static_cast<std::size_t>(kTeam));
  EXPECT_EQ(instances_taken(participant_, topics::kHostCommand, 32, by_host, host_of).size(), 32u);
  EXPECT_EQ(instances_taken(participant_, topics::kHostStatus, 32, by_host, host_of).size(), 32u);
  EXPECT_EQ(instances_taken(participant_, topics::kUgvVelocityCmd, 64, by_robot, robot_of).size(),
            64u);
  EXPECT_EQ(
      instances_taken(participant_, topics::kObstacleAvoidance, 64, by_robot, robot_of).size(),
      64u);
  EXPECT_EQ(instances_taken(participant_, topics::kEncoders, 64, by_robot, robot_of).size(), 64u);
}

/// How many of `rounds` getKey() calls on `type`, from each of two threads at once (agents "a" and
/// "b"), gave another handle than the same call alone.
template <class Type>
int concurrent_key_errors(Type& type, int rounds) {
  const auto handle_of = [&type](const char* agent) {
    StepDone sample;
    sample.agent(agent);
    eprosima::fastrtps::rtps::InstanceHandle_t h;
    type.getKey(&sample, &h);
    return h;
  };
  const auto a = handle_of("a");
  const auto b = handle_of("b");
  std::atomic<int> errors{0};
  const auto hammer = [&](const char* agent,
                          const eprosima::fastrtps::rtps::InstanceHandle_t& want) {
    StepDone sample;
    sample.agent(agent);
    for (int i = 0; i < rounds; ++i) {
      eprosima::fastrtps::rtps::InstanceHandle_t h;
      type.getKey(&sample, &h);
      if (!(h == want)) ++errors;
    }
  };
  std::thread ta(hammer, "a", a);
  std::thread tb(hammer, "b", b);
  ta.join();
  tb.join();
  return errors.load();
}

// Keys computed by a writer and the receive thread at once stay right (KeyLocked): the raw
// generated type support shares one key buffer and MD5 state between them.
TEST(KeyLocked, ConcurrentKeysOfOneTypeSupportAreEachRight) {
  KeyLocked<StepDonePubSubType> type;
  EXPECT_EQ(concurrent_key_errors(type, 200000), 0);
}

TEST_F(DdsTopics, TopicNamesAreUniqueAndFindable) {
  for (const TopicInfo& info : all_topics()) {
    const TopicInfo* found = find_topic(info.name);
    ASSERT_NE(found, nullptr);
    EXPECT_EQ(found, &info) << info.name << " declared twice";
  }
  EXPECT_EQ(find_topic("coop/no/such"), nullptr);
}

TEST_F(DdsTopics, OriginSetByCallerIsKept) {
  Reader<Odometry> reader(participant_, topics::kOdometry);
  Writer<Odometry> writer(participant_, topics::kOdometry);
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 1; }));
  Odometry odo;
  odo.robot_id(3);
  odo.header().origin().wall_time_ns(42);
  odo.header().origin().seq(7);
  std::vector<Odometry> got;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    writer.write(odo);
    eventually([&] { return reader.take(got) > 0; }, 100ms);
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got[0].header().origin().wall_time_ns(), 42);
  EXPECT_EQ(got[0].header().origin().seq(), 7u);
  EXPECT_EQ(got[0].robot_id(), 3u);
}

TEST_F(DdsTopics, AReusedMessageIsItsOwnOriginAtEveryWrite) {
  // Publishers reuse one message object; the origin stamped by the previous write must not
  // stick (every derived topic would inherit the first sample's stamp forever).
  Writer<Altimeter> writer(participant_, topics::kAltimeter);
  Altimeter msg;
  writer.write(msg);
  const auto first = msg.header().origin().wall_time_ns();
  EXPECT_EQ(msg.header().origin().seq(), 1u);
  std::this_thread::sleep_for(2ms);
  writer.write(msg);
  EXPECT_EQ(msg.header().origin().seq(), 2u);
  EXPECT_GT(msg.header().origin().wall_time_ns(), first);
  EXPECT_EQ(msg.header().origin().wall_time_ns(), msg.header().wall_time_ns());
  // A caller's origin (derived data) is kept even on a reused object.
  msg.header().origin().wall_time_ns(42);
  writer.write(msg);
  EXPECT_EQ(msg.header().origin().wall_time_ns(), 42);
}

TEST_F(DdsTopics, CallbackReaderDeliversOnArrival) {
  std::atomic<int> calls{0};
  Reader<Altimeter> reader(participant_, topics::kAltimeter,
                           [&](const Altimeter& a, const eprosima::fastdds::dds::SampleInfo&) {
                             if (a.height_m() == 1.5) {
                               ++calls;
                             }
                           });
  Writer<Altimeter> writer(participant_, topics::kAltimeter);
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 1; }));
  Altimeter a;
  a.height_m(1.5);
  for (int i = 0; i < 50 && calls.load() == 0; ++i) {
    writer.write(a);
    eventually([&] { return calls.load() > 0; }, 100ms);
  }
  EXPECT_GT(calls.load(), 0);
}

// The lockstep protocol's start: an agent run after another (--lockstep-after) may match that
// agent's StepDone writer only after the first tick's StepDone was written. Under the transient
// local `lockstep` profile it still gets it, and the last 8 of each agent, at the match.
TEST_F(DdsTopics, AStepDoneWrittenBeforeAReaderMatchedStillReachesIt) {
  Writer<StepDone> writer(participant_, topics::kStepDone);
  for (const char* agent : {"commander", "localizer"}) {
    for (std::uint64_t tick = 1; tick <= 10; ++tick) {
      StepDone d;
      d.agent(agent);
      d.tick(tick);
      ASSERT_TRUE(writer.write(d));
    }
  }
  std::mutex mutex;
  std::map<std::string, std::vector<std::uint64_t>> got;
  Reader<StepDone> reader(participant_, topics::kStepDone,
                          [&](const StepDone& d, const eprosima::fastdds::dds::SampleInfo&) {
                            std::lock_guard<std::mutex> lock(mutex);
                            got[d.agent().to_string()].push_back(d.tick());
                          });
  const std::vector<std::uint64_t> last_eight = {3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_TRUE(eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return got["commander"].size() >= 8 && got["localizer"].size() >= 8;
      },
      5s));
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(got["commander"], last_eight);
  EXPECT_EQ(got["localizer"], last_eight);
}

// The kill tests' detector of the Fast DDS shared-memory mutex stall (support/shm_stall.hpp):
// it counts the two lines Fast DDS logs for the stall, in this process, and no other warning;
// and it finds them in an agent's log.
TEST(ShmStall, TheWatchCountsTheStallWarningsOnly) {
  using eprosima::fastdds::dds::Log;
  const testing::ShmStallWatch watch;
  const auto warn = [](const char* message) {
    Log::QueueLog(message, Log::Context{__FILE__, __LINE__, __func__, "RTPS_TRANSPORT_SHM"},
                  Log::Kind::Warning);
  };
  warn("Buffer is being invalidated, segment_size may be insufficient");
  EXPECT_EQ(watch.seen(), 0u);
  warn("Interprocess mutex timeout when locking. Possible deadlock: owner died without unlocking?");
  EXPECT_EQ(watch.seen(), 1u);
  warn("SHM Port 44065 failure: the port is marked as not ok!");
  EXPECT_EQ(watch.seen(), 2u);
  EXPECT_EQ(testing::ShmStallWatch().seen(), 0u) << "a new watch counts from its start";
  EXPECT_TRUE(is_shm_mutex_stall(
      "[06:20:55.046] [ctrl_standby] [warning] [fastdds RTPS_TRANSPORT_SHM] SHM Port 44065 "
      "failure: the port is marked as not ok!\n"));
  EXPECT_FALSE(
      is_shm_mutex_stall("[fastdds RTPS_MSG_OUT] Error receiving data: No such "
                         "file or directory"));
}

TEST_F(DdsTopics, IncompatibleQosIsDetectedNotSilent) {
  // A reliable reader cannot be served by a best-effort writer.
  ReaderOptions reliable;
  reliable.qos_profile = "state";
  Reader<Altimeter> reader(participant_, topics::kAltimeter, {}, reliable);
  Writer<Altimeter> writer(participant_, topics::kAltimeter);
  EXPECT_TRUE(eventually([&] { return writer.incompatible() >= 1; }));
  EXPECT_EQ(writer.matched(), 0);
}

TEST_F(DdsTopics, UnknownEndpointProfileThrowsNamingIt) {
  WriterOptions o;
  o.qos_profile = "no_such_endpoint_profile";
  try {
    Writer<Altimeter> writer(participant_, topics::kAltimeter, o);
    FAIL() << "expected DdsError";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_endpoint_profile"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("coop/uav/altimeter"), std::string::npos);
  }
}

TEST(DefaultProfile, IsSharedMemoryPlusLoopbackUdpWithoutBuiltinTransports) {
  Participant p(ParticipantOptions{testing::unique_domain(), "", "", "profile_probe"});
  EXPECT_EQ(p.profile(), kDefaultProfile);
  const auto qos = p.raw()->get_qos();
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  ASSERT_EQ(qos.transport().user_transports.size(), 2u);
  bool udp_loopback_only = false;
  for (const auto& t : qos.transport().user_transports) {
    if (auto udp =
            std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      udp_loopback_only =
          udp->interfaceWhiteList.size() == 1 && udp->interfaceWhiteList[0] == "127.0.0.1";
    }
  }
  EXPECT_TRUE(udp_loopback_only);
}

class ParticipantId : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/coop-pid-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

/// Claims every free id of `domain`; returns their descriptors.
std::vector<int> claim_all(int domain, const std::string& dir) {
  std::vector<int> fds;
  for (int fd = -1; claim_participant_id(domain, dir, &fd) >= 0;) {
    fds.push_back(fd);
  }
  return fds;
}

TEST_F(ParticipantId, LiveClaimsAreExclusiveAndAReleasedIdIsFreeAgain) {
  int a = -1;
  const int id_a = claim_participant_id(7, dir_, &a);
  int b = -1;
  const int id_b = claim_participant_id(7, dir_, &b);
  ASSERT_GE(id_a, 0);
  ASSERT_GE(id_b, 0);
  EXPECT_NE(id_a, id_b);
  std::vector<int> rest = claim_all(7, dir_);
  EXPECT_EQ(rest.size(), 118u) << "ids 0..119, two taken";
  int none = -1;
  EXPECT_EQ(claim_participant_id(7, dir_, &none), -1) << "all held";
  release_participant_id(a);
  int again = -1;
  EXPECT_EQ(claim_participant_id(7, dir_, &again), id_a) << "the only free id";
  int other_domain = -1;
  EXPECT_GE(claim_participant_id(8, dir_, &other_domain), 0) << "ids are per domain";
  for (int fd : rest) release_participant_id(fd);
  release_participant_id(b);
  release_participant_id(again);
  release_participant_id(other_domain);
}

TEST_F(ParticipantId, AnIdGivenBackIsHandedOutLast) {
  int a = -1;
  const int first = claim_participant_id(9, dir_, &a);
  release_participant_id(a);
  for (int k = 0; k < 5; ++k) {
    int fd = -1;
    EXPECT_NE(claim_participant_id(9, dir_, &fd), first) << "claim " << k;
    release_participant_id(fd);
  }
}

TEST_F(ParticipantId, SkipsIdsWhosePortsALiveProcessHoldsAndReusesThoseOfDeadOnes) {
  // Domain 3: unicast ports 7400 + 750 + 10 + 2 id (discovery) and + 11 + 2 id (user data).
  // Id 0's discovery port is held (its lock flocked, as by a live Fast DDS participant that did
  // not claim its id here); id 1's user-data port was left by a dead process (lock free) and id
  // 2's by one that closed it while a peer held it (no lock file at all).
  std::ofstream(dir_ + "/fastrtps_port8160");
  std::ofstream(dir_ + "/fastrtps_port8160_el");
  const int held = ::open((dir_ + "/fastrtps_port8160_el").c_str(), O_RDONLY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX), 0);
  std::ofstream(dir_ + "/fastrtps_port8163");
  std::ofstream(dir_ + "/fastrtps_port8163_el");
  std::ofstream(dir_ + "/fastrtps_port8164");
  std::vector<int> fds = claim_all(3, dir_);
  EXPECT_EQ(fds.size(), 119u) << "every id but 0";
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/fastrtps_port8160")) << "a live owner's is kept";
  for (int fd : fds) release_participant_id(fd);
  ::close(held);
  fds = claim_all(3, dir_);
  EXPECT_EQ(fds.size(), 120u) << "id 0 is free once its holder is gone";
  for (int fd : fds) release_participant_id(fd);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/fastrtps_port8163"))
      << "a dead owner's port that no live process maps is removed: the next owner gets a fresh "
         "one, not a queue that may hold descriptors of buffers gone with their writers";
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/fastrtps_port8163_el"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/fastrtps_port8164"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/fastrtps_port8160")) << "its owner gone too";
}

// A dead owner's port that a live peer still maps (it keeps it open for its whole life) is kept
// for the next owner, whom that peer then reaches, and its id is handed out after every other.
TEST_F(ParticipantId, ADeadPortThatALivePeerMapsIsKeptAndItsIdHandedOutLast) {
  // Domain 4: ports 7400 + 1000 + 10 + 2 id; id 0's discovery port 8410, id 1's user data 8413.
  const std::string peer_held = dir_ + "/fastrtps_port8410";
  std::ofstream(peer_held) << std::string(4096, '\0');
  std::ofstream(dir_ + "/fastrtps_port8410_el");
  std::ofstream(dir_ + "/fastrtps_port8413") << std::string(4096, '\0');
  const int fd = ::open(peer_held.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* map = ::mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  const std::set<int> mapped = mapped_shm_ports(dir_);
  EXPECT_EQ(mapped, (std::set<int>{8410})) << "this process maps port 8410 only";
  std::vector<int> ids;
  std::vector<int> fds;
  for (int k = 0; k < 120; ++k) {
    int lock = -1;
    ids.push_back(claim_participant_id(4, dir_, &lock));
    fds.push_back(lock);
  }
  EXPECT_EQ(ids.back(), 0) << "the id whose dead port a live peer maps comes last";
  EXPECT_EQ(std::count(ids.begin(), ids.end(), -1), 0);
  EXPECT_TRUE(std::filesystem::exists(peer_held)) << "kept for the peer that maps it";
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/fastrtps_port8413")) << "unmapped: removed";
  for (int l : fds) release_participant_id(l);
  ::munmap(map, 4096);
  ::close(fd);
}

// The end of a launch cleans dead owners' shared memory only when no other process uses Fast DDS
// shared memory: fastdds_shm_users finds a process that maps a segment, and never the caller.
TEST_F(ParticipantId, TheUsersOfFastDdsSharedMemoryAreTheProcessesThatMapIt) {
  const std::string segment = dir_ + "/fastrtps_0123456789abcdef";
  std::ofstream(segment) << std::string(4096, '\0');
  std::ofstream(dir_ + "/other_file") << std::string(4096, '\0');
  const auto map_file = [](const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR);
    void* map = fd < 0 ? MAP_FAILED : ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
    if (fd >= 0) ::close(fd);
    return map;
  };
  void* mine = map_file(segment);
  ASSERT_NE(mine, MAP_FAILED);
  EXPECT_TRUE(fastdds_shm_users(dir_).empty()) << "the caller itself does not count";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const bool mapped =
        map_file(segment) != MAP_FAILED && map_file(dir_ + "/other_file") != MAP_FAILED;
    const char c = mapped ? '1' : '0';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    std::_Exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_EQ(c, '1');
  EXPECT_EQ(fastdds_shm_users(dir_), (std::set<int>{static_cast<int>(child)}));
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_TRUE(fastdds_shm_users(dir_).empty()) << "a dead process maps nothing";
  ::munmap(mine, 4096);
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_F(ParticipantId, AKilledHolderReleasesItsId) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int fd = -1;
    const int id = claim_participant_id(5, dir_, &fd);
    std::ofstream(dir_ + "/claimed") << id << "\n";
    ::pause();
    std::_Exit(0);
  }
  ASSERT_TRUE(eventually([&] {
    std::ifstream in(dir_ + "/claimed");
    std::string line;
    return static_cast<bool>(std::getline(in, line));
  }));
  int child_id = -1;
  std::ifstream(dir_ + "/claimed") >> child_id;
  ASSERT_GE(child_id, 0);
  std::vector<int> fds = claim_all(5, dir_);
  EXPECT_EQ(fds.size(), 119u) << "the child holds one id";
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  int fd = -1;
  EXPECT_EQ(claim_participant_id(5, dir_, &fd), child_id) << "SIGKILL released the child's claim";
  release_participant_id(fd);
  for (int f : fds) release_participant_id(f);
}

// Ports are 7400 + 250 domain + 10 + 2 id (+1): on domain 232 only ids 0..62 stay below 65536.
// Fast DDS refused a higher one ("Calculated port number is too high"): the bench on domain 232
// failed once that domain's low ids had all been used.
TEST_F(ParticipantId, TheHighestDomainHandsOutOnlyIdsWhosePortsExist) {
  std::vector<int> ids;
  std::vector<int> fds;
  for (int lock = -1, id = 0; (id = claim_participant_id(232, dir_, &lock)) >= 0;) {
    ids.push_back(id);
    fds.push_back(lock);
  }
  ASSERT_EQ(ids.size(), 63u);
  EXPECT_EQ(*std::max_element(ids.begin(), ids.end()), 62);
  EXPECT_LE(7400 + 250 * 232 + 11 + 2 * 62, 65535);
  for (int l : fds) release_participant_id(l);
  const std::vector<int> low = claim_all(0, dir_);
  EXPECT_EQ(low.size(), 120u) << "a low domain keeps its 120 ids";
  for (int l : low) release_participant_id(l);
}

TEST_F(ParticipantId, AnUnwritableDirectoryLeavesTheChoiceToFastDds) {
  int fd = 123;
  EXPECT_EQ(claim_participant_id(0, dir_ + "/missing", &fd), -1);
  EXPECT_EQ(fd, -1);
}

TEST(ParticipantIdInUse, TwoParticipantsOfOneDomainGetDistinctIds) {
  const int domain = testing::unique_domain();
  Participant a(ParticipantOptions{domain, "", "", "id_probe_a"});
  Participant b(ParticipantOptions{domain, "", "", "id_probe_b"});
  EXPECT_GE(a.participant_id(), 0);
  EXPECT_GE(b.participant_id(), 0);
  EXPECT_NE(a.participant_id(), b.participant_id());
  EXPECT_EQ(a.raw()->get_qos().wire_protocol().participant_id, a.participant_id());
}

/// Runs `body` in a forked process that then exits with 42; returns its exit code, or -1 if it
/// is still alive after `wait` (killed).
int exit_code_of(const std::function<void()>& body,
                 std::chrono::milliseconds wait = std::chrono::seconds(20)) {
  const pid_t child = ::fork();
  if (child == 0) {
    body();
    std::_Exit(42);
  }
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (::waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The teardown limit armed at `limit_s` (exit code `code`), then a minute's hang ("stuck in
/// teardown").
std::function<void()> stuck_teardown(double limit_s, int code) {
  return [limit_s, code] {
    set_teardown_exit_code(code);
    arm_teardown_alarm(limit_s);
    std::this_thread::sleep_for(std::chrono::seconds(60));
  };
}

// A process that stopped itself and then hangs in teardown must not keep its launcher waiting:
// it exits at the limit with the code its stop implies.
TEST(TeardownLimit, AProcessStuckInTeardownExitsAtTheLimit) {
  EXPECT_EQ(exit_code_of(stuck_teardown(0.3, 0)), 0);
  EXPECT_EQ(exit_code_of(stuck_teardown(0.3, 1)), 1) << "after a stuck transport";
  EXPECT_EQ(exit_code_of(stuck_teardown(0.0, 0), std::chrono::seconds(2)), -1)
      << "0 disables it: still hanging 2 s later";
}

TEST(TeardownLimit, ADisarmedLimitLeavesTheProcessAlone) {
  const int code = exit_code_of([] {
    arm_teardown_alarm(0.2);
    disarm_teardown_alarm();  // the run ended within the limit
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  });
  EXPECT_EQ(code, 42) << "the process ended on its own, not at the limit";
}

// End to end: an agent whose body hangs after its stop is ended at the limit, with exit code 0.
TEST(TeardownLimit, AnAgentStuckAfterItsStopIsEndedAtTheLimit) {
  const int code = exit_code_of([] {
    AgentRunner runner("teardown_probe", "monitor", "hangs after its stop");
    runner.set_teardown_limit(1.0);
    std::vector<std::string> args = {"teardown_probe", "--domain",
                                     std::to_string(testing::unique_domain()), "--status-rate",
                                     "10"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    runner.run(static_cast<int>(argv.size()), argv.data(), [](AgentContext& ctx) {
      ctx.stop_flag().request();
      std::this_thread::sleep_for(std::chrono::seconds(60));  // a teardown that never ends
      return 3;
    });
  });
  EXPECT_EQ(code, 0);
}

/// Runs an agent whose body logs `warning` twice as Fast DDS's RTPS_MSG_OUT would, then waits up
/// to `wait` for a stop; returns the exit code and whether the body saw the stop.
std::pair<int, bool> run_agent_logging(const std::string& warning, std::chrono::seconds wait,
                                       const std::string& log_level = "info") {
  AgentRunner runner("wedge_probe", "monitor", "logs one Fast DDS warning");
  std::vector<std::string> args = {"wedge_probe", "--domain",
                                   std::to_string(testing::unique_domain()), "--log-level",
                                   log_level};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  bool stopped = false;
  const int rc = runner.run(static_cast<int>(argv.size()), argv.data(), [&](AgentContext& ctx) {
    EPROSIMA_LOG_WARNING(RTPS_MSG_OUT, warning);
    EPROSIMA_LOG_WARNING(RTPS_MSG_OUT, warning);
    stopped = ctx.stop_flag().wait_until(std::chrono::steady_clock::now() + wait);
    return 0;
  });
  return {rc, stopped};
}

// Fast DDS's cryptic lines for the shared-memory mutex stall after a kill -9 (README "Faults")
// get one line that says what they mean, once per process; the lines themselves still show.
TEST(ShmStall, AnAgentSaysOnceWhatTheMutexTimeoutMeans) {
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  spdlog::default_logger()->sinks().push_back(sink);
  route_fastdds_log_to_spdlog();
  for (int i = 0; i < 3; ++i) {
    EPROSIMA_LOG_WARNING(RTPS_MSG_OUT,
                         "Interprocess mutex timeout when locking. Possible "
                         "deadlock: owner died without unlocking?");
    EPROSIMA_LOG_WARNING(RTPS_TRANSPORT_SHM,
                         "SHM Port 7413 failure: the port is marked as not ok!");
  }
  eprosima::fastdds::dds::Log::Flush();
  auto& sinks = spdlog::default_logger()->sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), sink), sinks.end());
  int explained = 0;
  int timeouts = 0;
  for (const std::string& line : sink->last_formatted()) {
    explained += line.find("mutex was left locked") != std::string::npos ? 1 : 0;
    timeouts += line.find("[fastdds RTPS_MSG_OUT] Interprocess mutex timeout") != std::string::npos;
  }
  EXPECT_EQ(explained, 1);
  EXPECT_GE(timeouts, 1) << "Fast DDS's own line is still logged";
}

// Fast DDS 2.9 on a shared-memory port stuck on a vanished segment (shm_reclaim.hpp) logs this
// forever; the agent stops at the first one and exits kExitShmStuck (75), so that its restart
// policy gives it a fresh participant id and port instead of leaving it deaf. (The wedge is acted
// on once per process: ctest runs each of these cases in a process of its own.)
TEST(ShmWedge, AnAgentWhoseSharedMemoryIsStuckStopsAndExitsSeventyFive) {
  const auto [rc, stopped] = run_agent_logging(
      "Error receiving data: No such file or directory - 0x1 (0x2)", std::chrono::seconds(10));
  EXPECT_TRUE(stopped) << "the wedge stopped the agent";
  EXPECT_EQ(rc, kExitShmStuck);
  EXPECT_EQ(kExitShmStuck, 75);
}

TEST(ShmWedge, TheAgentStopsEvenWhenItsLogLevelHidesWarnings) {
  const auto [rc, stopped] =
      run_agent_logging("Error receiving data: No such file or directory - 0x1 (0x2)",
                        std::chrono::seconds(10), "error");
  EXPECT_TRUE(stopped);
  EXPECT_EQ(rc, kExitShmStuck);
}

TEST(ShmWedge, AnotherReceiveErrorDoesNotStopTheAgent) {
  const auto [rc, stopped] =
      run_agent_logging("Error receiving data: Connection refused", std::chrono::seconds(1));
  EXPECT_FALSE(stopped);
  EXPECT_EQ(rc, 0);
}

}  // namespace
}  // namespace coop::dds
