// Scenario fields 22-24: the hosts of a team over several machines, the placement of its
// processes and their real-time scheduling, with located errors.
#include <gtest/gtest.h>

#include "coop/scenario/scenario.hpp"
#include "parse_error.hpp"

namespace coop::scenario {
namespace {

const char* kTeam = R"(name: "t"
ugvs { id: 1 position_m { x: 0.6 y: 0.1 } }
hosts { name: "a" address: "10.213.1.1" discovery_server_port: 11811 }
hosts { name: "b" address: "10.213.1.2" }
placement { process: "ugv_*" host: "b" }
)";

using testing::error_of;

TEST(ScenarioHosts, HostsAndPlacementParse) {
  const Scenario s = parse_scenario(kTeam, "scn.txtpb");
  ASSERT_EQ(s.hosts_size(), 2);
  EXPECT_EQ(s.hosts(0).discovery_server_port(), 11811u);
  EXPECT_EQ(s.placement(0).process(), "ugv_*");
  EXPECT_EQ(s.placement(0).host(), "b");
}

TEST(ScenarioHosts, UnknownHostIsRejectedWithLineAndTheKnownHosts) {
  std::string text = kTeam;
  text.replace(text.find("host: \"b\""), 9, "host: \"x\"");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("placement[0].host: unknown host 'x' (hosts: a, b)"), std::string::npos) << e;
}

TEST(ScenarioHosts, DuplicateNameOrAddressIsRejected) {
  std::string text = kTeam;
  text.replace(text.find("name: \"b\""), 9, "name: \"a\"");
  std::string e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("hosts[1].name: duplicate host name 'a'"), std::string::npos) << e;
  text = kTeam;
  text.replace(text.find("10.213.1.2"), 10, "10.213.1.1");
  e = error_of(text);
  EXPECT_NE(e.find("hosts[1].address: two hosts have the address 10.213.1.1"), std::string::npos)
      << e;
}

TEST(ScenarioHosts, AddressMustBeUnicastIpv4) {
  for (const char* bad : {"10.213.1", "host-b", "0.0.0.0", "239.1.2.3", "255.255.255.255"}) {
    std::string text = kTeam;
    text.replace(text.find("10.213.1.2"), 10, bad);
    const std::string e = error_of(text);
    EXPECT_NE(e.find("scn.txtpb:4:"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("hosts[1].address: "), std::string::npos) << bad << ": " << e;
  }
}

TEST(ScenarioHosts, ALoopbackHostMustBeTheOnlyOne) {
  std::string text = kTeam;
  text.replace(text.find("10.213.1.2"), 10, "127.0.0.1");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("hosts[1].address: a loopback address (127.x) is this machine"),
            std::string::npos)
      << e;
  const Scenario alone = parse_scenario(
      "name: \"t\"\nhosts { name: \"here\" address: \"127.0.0.1\" discovery_server_port: 1 }\n",
      "one.txtpb");
  EXPECT_EQ(alone.hosts(0).address(), "127.0.0.1");
}

TEST(ScenarioHosts, NameAndPortAreChecked) {
  std::string text = kTeam;
  text.replace(text.find("name: \"b\""), 9, "name: \"b c\"");
  std::string e = error_of(text);
  EXPECT_NE(e.find("hosts[1].name: must be 1-31 characters"), std::string::npos) << e;
  text = kTeam;
  text.replace(text.find("11811"), 5, "70000");
  e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("hosts[0].discovery_server_port: must be a UDP port"), std::string::npos) << e;
}

TEST(ScenarioHosts, PlacementNeedsHostsAndAProcess) {
  std::string e = error_of("name: \"t\"\nplacement { process: \"sim\" host: \"a\" }\n");
  EXPECT_NE(e.find("scn.txtpb:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("placement[0].host: the scenario lists no hosts"), std::string::npos) << e;
  std::string text = kTeam;
  text.replace(text.find("process: \"ugv_*\""), 16, "process: \"\"");
  e = error_of(text);
  EXPECT_NE(e.find("placement[0].process: must be a process name or glob"), std::string::npos) << e;
}

TEST(ScenarioHosts, LoopbackIsTheWhole127Network) {
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("127.255.3.9"));
  EXPECT_FALSE(is_loopback_address("10.213.1.1"));
  EXPECT_FALSE(is_loopback_address("128.0.0.1"));
  EXPECT_FALSE(is_loopback_address("127.x"));  // not an address
  EXPECT_FALSE(is_loopback_address("1270.0.0.1"));
  EXPECT_FALSE(is_loopback_address(""));
}

TEST(ScenarioScheduling, EntriesParseAndBadOnesAreRejectedWithLineAndField) {
  const Scenario s = parse_scenario(
      "name: \"t\"\nscheduling { process: \"ugv_*\" fifo_priority: 20 }\n"
      "scheduling { process: \"recorder\" }\n",
      "scn.txtpb");
  ASSERT_EQ(s.scheduling_size(), 2);
  EXPECT_EQ(s.scheduling(0).fifo_priority(), 20u);
  EXPECT_EQ(s.scheduling(1).fifo_priority(), 0u);

  std::string e = error_of("name: \"t\"\n\nscheduling { process: \"sim\" fifo_priority: 99 }\n");
  EXPECT_NE(e.find("scn.txtpb:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("scheduling[0].fifo_priority: must be 1..98"), std::string::npos) << e;
  e = error_of("name: \"t\"\nscheduling { fifo_priority: 5 }\n");
  EXPECT_NE(e.find("scheduling[0].process: must be a process name or glob"), std::string::npos)
      << e;
}

TEST(ScenarioScheduling, CpusParseAndAMalformedListIsNamedWithLineAndField) {
  const Scenario s = parse_scenario(
      "name: \"t\"\nscheduling { process: \"sim\" fifo_priority: 20 cpus: \"1\" }\n"
      "scheduling { process: \"ugv_*\" cpus: \"0,2-3\" }\n",
      "scn.txtpb");
  ASSERT_EQ(s.scheduling_size(), 2);
  EXPECT_EQ(s.scheduling(0).cpus(), "1");
  EXPECT_EQ(s.scheduling(1).cpus(), "0,2-3");
  EXPECT_EQ(s.scheduling(1).fifo_priority(), 0u);

  std::string e = error_of(
      "name: \"t\"\nscheduling { process: \"sim\" }\n\nscheduling { process: \"ugv_*\" "
      "cpus: \"3-1\" }\n");
  EXPECT_NE(e.find("scn.txtpb:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("scheduling[1].cpus: CPU list '3-1': range '3-1' runs backwards"),
            std::string::npos)
      << e;
  e = error_of("name: \"t\"\nscheduling { process: \"sim\" cpus: \"one\" }\n");
  EXPECT_NE(e.find("scheduling[0].cpus: CPU list 'one': 'one' is not a CPU number"),
            std::string::npos)
      << e;
}

}  // namespace
}  // namespace coop::scenario
