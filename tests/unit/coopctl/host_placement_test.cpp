// Which host runs which process, where the discovery servers are, and the portable command
// lines the host daemons expand (README "Several hosts").
#include "host_placement.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace coop::coopctl {
namespace {

scenario::Scenario team(const std::string& extra) {
  return scenario::parse_scenario(R"(name: "t"
ugvs { id: 1 position_m { x: 1 } }
ugvs { id: 2 position_m { x: 2 } }
hosts { name: "a" address: "10.0.0.1" discovery_server_port: 11811 }
hosts { name: "b" address: "10.0.0.2" discovery_server_port: 11900 }
hosts { name: "c" address: "10.0.0.3" }
)" + extra,
                                  "t.txtpb");
}

std::vector<ProcessSpec> plan(const scenario::Scenario& s) {
  LaunchOptions o;
  o.bin_dir = "/b";
  o.scenario_path = "/s.txtpb";
  o.recording_path = "/r.mcap";
  return plan_team(s, o);
}

std::string error_of(const scenario::Scenario& s, const std::string& host,
                     const std::string& servers = "",
                     const std::vector<std::string>& addresses = {}) {
  try {
    place_team(s, plan(s), host, servers, addresses);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(HostPlacement, FirstMatchingPatternWinsAndTheRestStaysLocal) {
  const auto s = team(
      "placement { process: \"ugv_1\" host: \"c\" }\n"
      "placement { process: \"ugv_*\" host: \"b\" }\n"
      "placement { process: \"uav\" host: \"c\" }\n");
  const auto p = place_team(s, plan(s), "a", "", {});
  EXPECT_TRUE(p.distributed());
  EXPECT_EQ(p.host_of.at("ugv_1"), "c");
  EXPECT_EQ(p.host_of.at("ugv_2"), "b");
  EXPECT_EQ(p.host_of.at("uav"), "c");
  EXPECT_EQ(p.host_of.at("sim"), "a");
  EXPECT_TRUE(p.is_local("sim"));
  EXPECT_FALSE(p.is_local("ugv_2"));
  EXPECT_EQ(p.remote_hosts(), (std::vector<std::string>{"b", "c"}));
}

TEST(HostPlacement, TheRecorderStaysWithTheLaunch) {
  const auto s = team("placement { process: \"*\" host: \"b\" }\n");
  const auto p = place_team(s, plan(s), "a", "", {});
  EXPECT_EQ(p.host_of.at("recorder"), "a") << "the report reads its recording";
  EXPECT_EQ(p.host_of.at("sim"), "b");
}

TEST(HostPlacement, LocalHostFoundByAddressOrNamed) {
  const auto s = team("");
  EXPECT_EQ(place_team(s, plan(s), "", "", {"192.168.9.9", "10.0.0.2"}).local_host, "b");
  EXPECT_EQ(place_team(s, plan(s), "", "", {"10.0.0.2"}).local_address, "10.0.0.2");
  EXPECT_NE(error_of(s, "", "", {"192.168.9.9"}).find("none of the scenario's host addresses"),
            std::string::npos);
  EXPECT_NE(error_of(s, "", "", {"10.0.0.1", "10.0.0.2"}).find("several hosts (a, b)"),
            std::string::npos);
  EXPECT_NE(error_of(s, "z").find("--host 'z' is not a host of the scenario"), std::string::npos);
}

TEST(HostPlacement, APatternThatMatchesNothingIsRefused) {
  const auto s = team("placement { process: \"ugb_*\" host: \"b\" }\n");
  const std::string e = error_of(s, "a");
  EXPECT_NE(e.find("placement[0]: 'ugb_*' matches no process of the team"), std::string::npos) << e;
  EXPECT_NE(e.find("ugv_1"), std::string::npos) << "lists the processes: " << e;
}

TEST(HostPlacement, ScenarioServersAreStartedAndOneMustBeOnTheLaunchingHost) {
  const auto s = team("");
  const auto p = place_team(s, plan(s), "a", "", {});
  ASSERT_EQ(p.servers.size(), 2u);
  EXPECT_TRUE(p.start_servers);
  EXPECT_EQ(p.servers[1].id, 1);
  EXPECT_EQ(p.servers[1].host, "b");
  EXPECT_EQ(format_servers(p.servers), "10.0.0.1:11811;10.0.0.2:11900");
  const std::string e = error_of(s, "c");
  EXPECT_NE(e.find("no discovery server on the launching host 'c'"), std::string::npos) << e;
}

TEST(HostPlacement, GivenServersAreUsedAsTheyAre) {
  const auto s = team("");
  const auto p = place_team(s, plan(s), "c", ";10.0.0.9:7000", {});
  EXPECT_FALSE(p.start_servers);
  ASSERT_EQ(p.servers.size(), 1u);
  EXPECT_EQ(p.servers[0].id, 1) << "an empty entry skips id 0, as in ROS_DISCOVERY_SERVER";
  EXPECT_EQ(p.servers[0].port, 7000);
  EXPECT_EQ(format_servers(p.servers), ";10.0.0.9:7000");
  EXPECT_NE(error_of(s, "c", "10.0.0.9:99999").find("expected IPV4[:PORT]"), std::string::npos);
  EXPECT_NE(error_of(s, "c", "server-a").find("'server-a'"), std::string::npos);
}

TEST(HostPlacement, NoHostsMeansOneMachine) {
  const auto s = scenario::parse_scenario("name: \"t\"\nugvs { id: 1 }\n", "t.txtpb");
  EXPECT_FALSE(place_team(s, plan(s), "", "", {}).distributed());
}

TEST(HostPlacement, ALoopbackHostIsThisMachineWithItsDiscoveryServer) {
  const auto s = scenario::parse_scenario(
      "name: \"t\"\nugvs { id: 1 }\n"
      "hosts { name: \"here\" address: \"127.0.0.1\" discovery_server_port: 11811 }\n",
      "t.txtpb");
  // No interface carries 127.0.0.1 in the address list (loopback is left out of it).
  const auto p = place_team(s, plan(s), "", "", {"10.0.0.2"});
  EXPECT_EQ(p.local_host, "here");
  EXPECT_TRUE(p.remote_hosts().empty()) << "every process runs here";
  EXPECT_TRUE(p.is_local("sim"));
  EXPECT_TRUE(p.is_local("ugv_1"));
  EXPECT_TRUE(p.start_servers);
  EXPECT_EQ(format_servers(p.servers), "127.0.0.1:11811");
}

TEST(HostPlacement, CommandLinesTravelWithoutTheLauncherPaths) {
  const std::vector<std::string> argv = {"/b/agents/ugv/coop_ugv", "--scenario", "/s.txtpb", "--id",
                                         "2"};
  const auto portable = portable_argv(argv, "/b", "/s.txtpb");
  EXPECT_EQ(portable, (std::vector<std::string>{"{bin}/agents/ugv/coop_ugv", "--scenario",
                                                "{scenario}", "--id", "2"}));
  EXPECT_EQ(expand_argv(portable, "/other/build", "/run/scenario.txtpb", "/p.xml"),
            (std::vector<std::string>{"/other/build/agents/ugv/coop_ugv", "--scenario",
                                      "/run/scenario.txtpb", "--id", "2"}));
  // A bare command name is looked up in PATH on the host that runs it.
  const auto sh = expand_argv({"sh", "-c", "true"}, "/b", "/s", "/p.xml");
  EXPECT_EQ(sh[0].front(), '/');
  EXPECT_EQ(sh[0].substr(sh[0].size() - 3), "/sh");
}

TEST(HostPlacement, DiscoveryServerProcessIsRestartedFastDiscoveryServer) {
  const ProcessSpec p = discovery_server_process({1, "10.0.0.2", 11900, "b"});
  EXPECT_EQ(p.name, "discovery_1");
  EXPECT_TRUE(p.restart);
  EXPECT_EQ(p.argv,
            (std::vector<std::string>{"fast-discovery-server", "-i", "1", "-l", "10.0.0.2", "-p",
                                      "11900", "-x", "coop_discovery_server@{profiles}"}));
  EXPECT_EQ(expand_argv(p.argv, "/b", "/s", "/etc/coop.xml").back(),
            "coop_discovery_server@/etc/coop.xml");
}

}  // namespace
}  // namespace coop::coopctl
