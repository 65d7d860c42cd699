// In-process DDS tests (label dds) of what the scale work added to core/dds: the robot content
// filter (only one robot's samples reach a filtered reader; the robot id is read from any
// per-robot type), the participant's match counts reported on coop/status, and the default
// profile's unicast over shared memory only (UDPv4 kept for the discovery multicast).
#include <chrono>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/core/StackAllocatedSequence.hpp>

#include "coop/dds/match_watch.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/robot_filter.hpp"
#include "coop/dds/shm_unicast.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "support/eventually.hpp"
#include "support/process.hpp"

namespace coop::dds {
namespace {

using namespace std::chrono_literals;

using coop::testing::eventually;

template <class T, class PubSub>
eprosima::fastrtps::rtps::SerializedPayload_t serialized(T& sample) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return payload;
}

TEST(RobotFilter, ReadsTheRobotIdOfEveryPerRobotType) {
  WheelEncoders e;
  e.header().sender("a_rather_long_sender_name_31_ch");
  e.header().origin().sender("sim");
  e.robot_id(7);
  std::uint32_t id = 0;
  ASSERT_TRUE(robot_id_of(serialized<WheelEncoders, WheelEncodersPubSubType>(e), &id));
  EXPECT_EQ(id, 7U);
  LaserScan s;
  s.robot_id(42);
  s.ranges_m(std::vector<float>(360, 1.5F));
  ASSERT_TRUE(robot_id_of(serialized<LaserScan, LaserScanPubSubType>(s), &id));
  EXPECT_EQ(id, 42U);
  UgvVelocityCommand c;
  c.robot_id(3);
  ASSERT_TRUE(robot_id_of(serialized<UgvVelocityCommand, UgvVelocityCommandPubSubType>(c), &id));
  EXPECT_EQ(id, 3U);
}

TEST(RobotFilter, RefusesATruncatedPayloadAndABadParameter) {
  WheelEncoders e;
  e.robot_id(7);
  auto payload = serialized<WheelEncoders, WheelEncodersPubSubType>(e);
  payload.length = 12;  // encapsulation and part of the header
  std::uint32_t id = 0;
  EXPECT_FALSE(robot_id_of(payload, &id));
  RobotIdFilter filter(7);
  EXPECT_FALSE(filter.evaluate(payload, {}, {}));

  auto& factory = RobotIdFilterFactory::instance();
  eprosima::fastdds::dds::IContentFilter* made = nullptr;
  const char* bad[] = {"x7"};
  eprosima::fastdds::dds::StackAllocatedSequence<const char*, 1> params;
  params.length(1);
  params[0] = bad[0];
  EXPECT_NE(factory.create_content_filter(kRobotFilterClass, "coop::WheelEncoders", nullptr,
                                          kRobotFilterExpression, params, made),
            ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(made, nullptr);
  const char* good[] = {"7"};
  params[0] = good[0];
  EXPECT_NE(factory.create_content_filter(kRobotFilterClass, "coop::WheelEncoders", nullptr,
                                          "robot_id > %0", params, made),
            ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(factory.create_content_filter(kRobotFilterClass, "coop::WheelEncoders", nullptr,
                                          kRobotFilterExpression, params, made),
            ReturnCode_t::RETCODE_OK);
  ASSERT_NE(made, nullptr);
  factory.delete_content_filter(kRobotFilterClass, made);
}

TEST(RobotFilter, AFilteredReaderGetsOnlyItsRobot) {
  // The agents are separate processes: exercise that path (transport and writer-side filter),
  // not Fast DDS's intra-process shortcut between two participants of this process.
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  const int domain = testing::unique_domain();
  Participant pub(ParticipantOptions{domain, "", "", "filter_pub"});
  Participant sub(ParticipantOptions{domain, "", "", "filter_sub"});
  std::mutex mutex;
  std::multiset<std::uint32_t> got;
  ReaderOptions only_2;
  only_2.robot_id = 2;
  Reader<WheelEncoders> filtered(
      sub, topics::kEncoders,
      [&](const WheelEncoders& m, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        got.insert(m.robot_id());
      },
      only_2);
  Reader<WheelEncoders> all(sub, topics::kEncoders);
  Writer<WheelEncoders> writer(pub, topics::kEncoders);
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 2; })) << "no match";
  // Written until robot 2's samples flow (the writer learns the reader's filter with its
  // discovery data, which may come a moment after the match).
  WheelEncoders e;
  const auto robot_2_flows = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return got.count(2) >= 20;
  };
  for (int round = 0; round < 2000 && !robot_2_flows(); ++round) {
    for (std::uint32_t id : {1U, 2U, 3U}) {
      e.robot_id(id);
      ASSERT_TRUE(writer.write(e));
    }
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_TRUE(robot_2_flows()) << "robot 2: " << got.count(2) << ", filtered reader matched "
                               << filtered.matched();
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(got.count(1), 0U);
  EXPECT_EQ(got.count(3), 0U);
  std::vector<WheelEncoders> unfiltered;
  all.take(unfiltered);
  std::set<std::uint32_t> ids;
  for (const auto& s : unfiltered) ids.insert(s.robot_id());
  EXPECT_EQ(ids, (std::set<std::uint32_t>{1, 2, 3}));
}

TEST(MatchCounts, CountEndpointsAndTheirMatchesIncludingOwnOnes) {
  const int domain = testing::unique_domain();
  Participant a(ParticipantOptions{domain, "", "", "count_a"});
  Participant b(ParticipantOptions{domain, "", "", "count_b"});
  Writer<SimClock> clock(a, topics::kSimClock);
  Reader<SimClock> own(a, topics::kSimClock);
  Reader<SimClock> remote(b, topics::kSimClock);
  ASSERT_TRUE(eventually([&] {
    const MatchCounts c = count_matches(a);
    return c.matched_readers == 2 && c.matched_writers == 1 &&
           count_matches(b).matched_writers == 1;
  }));
  const MatchCounts c = count_matches(a);
  EXPECT_EQ(c.writers, 1U);
  EXPECT_EQ(c.readers, 1U);
  const MatchCounts cb = count_matches(b);
  EXPECT_EQ(cb.writers, 0U);
  EXPECT_EQ(cb.readers, 1U);
  EXPECT_EQ(cb.matched_writers, 1U);
}

TEST(MatchCounts, AMatchChangeRaisesTheSignal) {
  const int domain = testing::unique_domain();
  Participant a(ParticipantOptions{domain, "", "", "signal_a"});
  auto& signal = MatchSignal::instance();
  std::uint64_t seen = 0;
  signal.wait(&seen, std::chrono::steady_clock::now(), [] { return false; });  // catch up
  Writer<SimClock> clock(a, topics::kSimClock);
  Reader<SimClock> reader(a, topics::kSimClock);
  EXPECT_TRUE(signal.wait(&seen, std::chrono::steady_clock::now() + 5s, [] { return false; }));
}

TEST(ShmUnicast, DefaultProfileAnnouncesSharedMemoryUnicastOnly) {
  Participant p(ParticipantOptions{testing::unique_domain(), "coop_local", "", "shm_unicast"});
  const auto qos = p.raw()->get_qos();
  const auto& wire = qos.wire_protocol();
  ASSERT_FALSE(wire.default_unicast_locator_list.empty());
  for (const auto& l : wire.default_unicast_locator_list) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_SHM);
  }
  for (const auto& l : wire.builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_SHM);
  }
  ASSERT_FALSE(wire.builtin.metatrafficMulticastLocatorList.empty());
  for (const auto& l : wire.builtin.metatrafficMulticastLocatorList) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4);
  }
}

TEST(ShmUnicast, UdpOnlyProfileIsLeftAlone) {
  Participant p(ParticipantOptions{testing::unique_domain(), "coop_udp_local", "", "udp_only"});
  const auto qos = p.raw()->get_qos();
  for (const auto& l : qos.wire_protocol().default_unicast_locator_list) {
    EXPECT_NE(l.kind, LOCATOR_KIND_SHM);
  }
}

TEST(ShmUnicast, AnUnknownValueIsRefused) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  qos.properties().properties().emplace_back(kUnicastProperty, "udp");
  EXPECT_THROW(apply_unicast_property(qos, "test"), DdsError);
  eprosima::fastdds::dds::DomainParticipantQos none;
  EXPECT_FALSE(apply_unicast_property(none, "test"));
}

}  // namespace
}  // namespace coop::dds
