// The scenario's qos { } (field 21): parsed into the agents' --qos settings, validated with
// file:line:column: field messages.
#include <string>

#include <gtest/gtest.h>

#include "coop/scenario/scenario.hpp"
#include "parse_error.hpp"

namespace coop::scenario {
namespace {

const std::string kTeam = R"(name: "t"
ugvs { id: 1 position_m { x: 0.6 y: 0.1 } }
)";

using testing::error_of;

TEST(ScenarioQos, NoQosMeansTheXmlProfiles) {
  const Scenario s = parse_scenario(kTeam, "scn.txtpb");
  EXPECT_TRUE(qos_settings(s).empty());
  EXPECT_EQ(participant_profile(s), "");
}

TEST(ScenarioQos, EveryFieldReachesTheSettings) {
  const Scenario s = parse_scenario(kTeam +
                                        "qos { reliability: RELIABLE depth: 8 deadline_scale: 2 "
                                        "lease_ms: 500 transport: UDP }\n",
                                    "scn.txtpb");
  EXPECT_EQ(runtime::format_qos_settings(qos_settings(s)),
            "reliability=reliable,depth=8,deadline_scale=2,lease_ms=500,transport=udp");
  EXPECT_EQ(participant_profile(s), "coop_udp_local");
  const Scenario b =
      parse_scenario(kTeam + "qos { reliability: BEST_EFFORT deadline_ms: 0 }\n", "scn.txtpb");
  EXPECT_EQ(runtime::format_qos_settings(qos_settings(b)), "reliability=best_effort,deadline_ms=0");
}

TEST(ScenarioQos, PresetIsKeptAndItsTransportChoosesTheProfile) {
  const Scenario s = parse_scenario(kTeam + "qos { preset: \"udp_only\" }\n", "scn.txtpb");
  EXPECT_EQ(runtime::format_qos_settings(qos_settings(s)), "preset=udp_only");
  EXPECT_EQ(participant_profile(s), "coop_udp_local");
}

TEST(ScenarioQos, BadValuesNameFileLineAndField) {
  EXPECT_EQ(error_of(kTeam + "qos {\n  depth: 0\n}\n"),
            "scn.txtpb:4:3: qos.depth: 0 is outside 1..256");
  EXPECT_EQ(error_of(kTeam + "qos { lease_ms: 1 }\n").rfind("scn.txtpb:3:", 0), 0u);
  EXPECT_NE(error_of(kTeam + "qos { lease_ms: 1 }\n").find("qos.lease_ms: 1 is outside"),
            std::string::npos);
  EXPECT_NE(error_of(kTeam + "qos { deadline_scale: -2 }\n").find("qos.deadline_scale:"),
            std::string::npos);
  EXPECT_NE(error_of(kTeam + "qos { deadline_scale: 2 deadline_ms: 10 }\n")
                .find("qos.deadline_ms: give deadline_scale or deadline_ms, not both"),
            std::string::npos);
  EXPECT_NE(error_of(kTeam + "qos { preset: \"fastest\" }\n")
                .find("qos.preset: unknown preset 'fastest' (presets: defaults,"),
            std::string::npos);
  EXPECT_NE(error_of(kTeam + "qos { reliability: 7 }\n").find("qos.reliability:"),
            std::string::npos);
}

TEST(ScenarioQos, UnknownEnumValueIsASyntaxError) {
  EXPECT_EQ(error_of(kTeam + "qos { reliability: SOMETIMES }\n").rfind("scn.txtpb:3:", 0), 0u);
}

TEST(ScenarioQos, TransportMustAgreeWithQosProfile) {
  EXPECT_NE(error_of(kTeam + "qos_profile: \"coop_local\"\nqos { transport: SHM }\n")
                .find("qos.transport: runs on participant profile 'coop_shm_only', but "
                      "qos_profile says 'coop_local'"),
            std::string::npos);
  EXPECT_EQ(error_of(kTeam + "qos_profile: \"coop_local\"\nqos { transport: SHM_UDP }\n"), "");
}

}  // namespace
}  // namespace coop::scenario
