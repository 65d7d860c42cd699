// The coop_hosts participant profile (label dds): built from the XML profile, then made a
// discovery CLIENT of $COOP_DISCOVERY_SERVERS with UDPv4 restricted to 127.0.0.1 and
// $COOP_INTERFACE; the default profile ignores both variables. Addresses here are loopback only.
#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "coop/dds/participant.hpp"

namespace coop::dds {
namespace {

namespace rtps = eprosima::fastrtps::rtps;

/// Sets the two variables for one test and restores them after.
class HostsEnv : public ::testing::Test {
 protected:
  void TearDown() override {
    ::unsetenv(kDiscoveryServersEnv);
    ::unsetenv(kInterfaceEnv);
  }
  static void set(const char* servers, const char* address) {
    if (servers != nullptr) ::setenv(kDiscoveryServersEnv, servers, 1);
    if (address != nullptr) ::setenv(kInterfaceEnv, address, 1);
  }
  static std::vector<std::string> udp_whitelist(Participant& p) {
    for (const auto& t : p.raw()->get_qos().transport().user_transports) {
      if (const auto* udp =
              dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get())) {
        return udp->interfaceWhiteList;
      }
    }
    return {};
  }
};

TEST(DiscoveryServers, ParsedLikeRosDiscoveryServer) {
  const auto s = parse_discovery_servers(" 127.0.0.1:11811 ; ;127.0.0.1 ");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].id, 0);
  EXPECT_EQ(s[0].port, 11811);
  EXPECT_EQ(s[1].id, 2) << "an empty entry skips an id";
  EXPECT_EQ(s[1].port, kDefaultDiscoveryPort);
  EXPECT_EQ(format_discovery_servers(s), "127.0.0.1:11811;;127.0.0.1:11811");
  EXPECT_THROW(parse_discovery_servers(""), DdsError);
  EXPECT_THROW(parse_discovery_servers("127.0.0.1:0"), DdsError);
  EXPECT_THROW(parse_discovery_servers("server-a:11811"), DdsError);
  EXPECT_THROW(parse_discovery_servers("239.0.0.1:11811"), DdsError);
}

TEST_F(HostsEnv, WithoutServersOrAddressTheProfileRefusesToStart) {
  try {
    Participant p(ParticipantOptions{91, kHostsProfile, "", "hosts_test"});
    FAIL() << "created without $COOP_DISCOVERY_SERVERS";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("COOP_DISCOVERY_SERVERS"), std::string::npos) << e.what();
  }
  set("127.0.0.1:11811", "not-an-address");
  try {
    Participant p(ParticipantOptions{91, kHostsProfile, "", "hosts_test"});
    FAIL() << "created with a bad $COOP_INTERFACE";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("COOP_INTERFACE"), std::string::npos) << e.what();
  }
}

TEST_F(HostsEnv, ClientOfEveryServerWithUdpOnLoopbackAndTheHostAddress) {
  set("127.0.0.1:11811;127.0.0.1:11812", "127.0.0.2");
  Participant p(ParticipantOptions{91, kHostsProfile, "", "hosts_test"});
  const auto qos = p.raw()->get_qos();
  const auto& discovery = qos.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(discovery.discoveryProtocol, rtps::DiscoveryProtocol_t::CLIENT);
  ASSERT_EQ(discovery.m_DiscoveryServers.size(), 2u);
  rtps::GuidPrefix_t second;
  ASSERT_TRUE(rtps::get_server_client_default_guidPrefix(1, second));
  EXPECT_EQ(discovery.m_DiscoveryServers.back().guidPrefix, second)
      << "entry 1 is `fastdds discovery -i 1`";
  EXPECT_EQ(discovery.m_DiscoveryServers.back().metatrafficUnicastLocatorList.begin()->port,
            11812u);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_EQ(udp_whitelist(p), (std::vector<std::string>{"127.0.0.1", "127.0.0.2"}));
  EXPECT_EQ(qos.transport().user_transports.size(), 2u) << "shared memory kept";
  EXPECT_EQ(qos.wire_protocol().builtin.discovery_config.leaseDuration.seconds, 3)
      << "the rest comes from the XML profile";
  EXPECT_EQ(discovery.discoveryServer_client_syncperiod,
            eprosima::fastrtps::Duration_t(0, 100000000))
      << "clients announce every 100 ms until a server answers";
}

TEST_F(HostsEnv, OnOneMachineDataGoesOverSharedMemoryAndDiscoveryOverLoopback) {
  set("127.0.0.1:11811", "127.0.0.1");
  Participant p(ParticipantOptions{91, kHostsProfile, "", "hosts_test"});
  const auto& wire = p.raw()->get_qos().wire_protocol();
  ASSERT_FALSE(wire.default_unicast_locator_list.empty());
  for (const auto& l : wire.default_unicast_locator_list) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_SHM);
  }
  ASSERT_FALSE(wire.builtin.metatrafficUnicastLocatorList.empty());
  for (const auto& l : wire.builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4);
    EXPECT_EQ(rtps::IPLocator::toIPv4string(l), "127.0.0.1");
  }
}

TEST_F(HostsEnv, WithAHostAddressUnicastKeepsEveryTransport) {
  set("127.0.0.1:11811", "127.0.0.2");
  Participant p(ParticipantOptions{91, kHostsProfile, "", "hosts_test"});
  const auto& wire = p.raw()->get_qos().wire_protocol();
  EXPECT_TRUE(wire.default_unicast_locator_list.empty())
      << "Fast DDS's defaults: a unicast locator per transport, so remote hosts are reached";
}

TEST_F(HostsEnv, TheDefaultProfileIgnoresTheHostsVariables) {
  set("127.0.0.1:11811", "127.0.0.2");
  Participant p(ParticipantOptions{91, kDefaultProfile, "", "hosts_test"});
  const auto qos = p.raw()->get_qos();
  EXPECT_EQ(qos.wire_protocol().builtin.discovery_config.discoveryProtocol,
            rtps::DiscoveryProtocol_t::SIMPLE);
  EXPECT_EQ(udp_whitelist(p), (std::vector<std::string>{"127.0.0.1"}));
}

}  // namespace
}  // namespace coop::dds
