#include "coop/scenario/scenario.hpp"
#include "parse_error.hpp"

#include <gtest/gtest.h>

namespace coop::scenario {
namespace {

const char* kGood = R"(name: "t"
uav { position_m { x: 0.3 y: -0.2 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.6 y: 0.1 } }
ugvs { id: 2 position_m { x: 0.05 y: 0.55 } }
obstacles { center_m { x: 2.26 y: 0.25 } radius_m: 0.2 }
mission { gamma_star: 0.0625 k_p { x: 1 y: 1 z: 1 } k_s: 1 scheme: SCHEME_2_ADAPTIVE }
)";

using testing::error_of;

TEST(Scenario, ParsesAValidFile) {
  const Scenario s = parse_scenario(kGood, "scn.txtpb");
  EXPECT_EQ(s.ugvs_size(), 2);
  EXPECT_EQ(s.ugvs(1).id(), 2u);
  EXPECT_DOUBLE_EQ(s.obstacles(0).radius_m(), 0.2);
  EXPECT_EQ(s.mission().scheme(), SCHEME_2_ADAPTIVE);
}

TEST(Scenario, SyntaxErrorNamesFileLineAndColumn) {
  const std::string e = error_of("name: \"t\"\nugvs { id: 1 position_m { x: 0.6 y: } }\n");
  EXPECT_EQ(e.rfind("scn.txtpb:2:", 0), 0u) << e;
}

TEST(Scenario, UnknownFieldNamed) {
  const std::string e = error_of("name: \"t\"\nugvs { idd: 1 }\n");
  EXPECT_EQ(e.rfind("scn.txtpb:2:", 0), 0u) << e;
  EXPECT_NE(e.find("idd"), std::string::npos) << e;
}

TEST(Scenario, BadValueNamesLineAndFieldPath) {
  std::string text = kGood;
  text.replace(text.find("radius_m: 0.2"), 13, "radius_m: -0.2");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("obstacles[0].radius_m: must be > 0"), std::string::npos) << e;
}

TEST(Scenario, DuplicateUgvIdRejected) {
  std::string text = kGood;
  text.replace(text.find("id: 2"), 5, "id: 1");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("scn.txtpb:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("ugvs[1].id: duplicate robot id 1"), std::string::npos) << e;
}

TEST(Scenario, FaultScheduleValuesAreChecked) {
  std::string text = kGood;
  text += "faults { at_s: 5 target: \"ugv:1\" signal: \"STOP\" restart_after_s: 1 }\n";
  EXPECT_EQ(error_of(text), "");
  std::string bad = kGood;
  bad += "faults { at_s: 5 target: \"ugv:1\" signal: \"HUP\" }\n";
  std::string e = error_of(bad);
  EXPECT_NE(e.find("scn.txtpb:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("faults[0].signal: must be KILL, TERM, STOP or CONT"), std::string::npos) << e;
  bad = kGood;
  bad += "faults { at_s: -1 target: \"uav\" }\n";
  e = error_of(bad);
  EXPECT_NE(e.find("faults[0].at_s: must be >= 0"), std::string::npos) << e;
  bad = kGood;
  bad += "campaign { events: 5000 }\n";
  e = error_of(bad);
  EXPECT_NE(e.find("campaign.events: at most 1000 events"), std::string::npos) << e;
}

TEST(Scenario, SensorPhasesParseAndANegativeOneIsRejectedWithLineAndField) {
  const Scenario s = parse_scenario(
      std::string(kGood) + "sensor_phases { imu_s: 0.002 encoder_s: 0.005 }\n", "scn.txtpb");
  EXPECT_DOUBLE_EQ(s.sensor_phases().imu_s(), 0.002);
  EXPECT_DOUBLE_EQ(s.sensor_phases().encoder_s(), 0.005);
  EXPECT_FALSE(s.sensor_phases().has_camera_s());
  const std::string e = error_of(std::string(kGood) + "sensor_phases { camera_s: -0.001 }\n");
  EXPECT_NE(e.find("sensor_phases.camera_s: must be in [0, 1) s"), std::string::npos) << e;
  EXPECT_NE(e.find("scn.txtpb:"), std::string::npos) << e;
}

TEST(Scenario, NonPositiveGainRejected) {
  std::string text = kGood;
  text.replace(text.find("k_p { x: 1"), 10, "k_p { x: 0");
  EXPECT_NE(error_of(text).find("mission.k_p: every component must be > 0"), std::string::npos);
}

TEST(Scenario, NegativeRateAndProbabilityOutOfRangeRejected) {
  EXPECT_NE(error_of(std::string(kGood) + "rates { camera_hz: -30 }\n")
                .find("rates.camera_hz: must be a rate"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kGood) + "rates { physics_hz: 0 }\n")
                .find("rates.physics_hz: must be a rate"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kGood) + "noise { camera_miss_probability: 1.5 }\n")
                .find("noise.camera_miss_probability: must be in [0, 1]"),
            std::string::npos);
}

TEST(Scenario, UavBelowGroundRejected) {
  std::string text = kGood;
  text.replace(text.find("z: 1.5"), 6, "z: -1");
  EXPECT_NE(error_of(text).find("uav.position_m.z: must be >= 0"), std::string::npos);
}

TEST(Scenario, MissingFileNamed) {
  try {
    load_scenario_file("/nonexistent/s.txtpb");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/s.txtpb"), std::string::npos);
  }
}

}  // namespace
}  // namespace coop::scenario
