// The scenario file's sensor rates and phases reach the simulator's world configuration.
#include <gtest/gtest.h>

#include "coop/scenario/scenario.hpp"
#include "coop/sim/world.hpp"
#include "scenario_world.hpp"

namespace coop::sim {
namespace {

TEST(ScenarioWorld, SensorPhasesAndRatesReachTheWorld) {
  const scenario::Scenario s = scenario::parse_scenario(
      "name: \"t\"\nugvs { id: 1 }\nrates { camera_hz: 100 }\n"
      "sensor_phases { imu_s: 0.002 altimeter_s: 0.004 velocity_s: 0.014 encoder_s: 0.005 "
      "laser_s: 0.003 ground_truth_s: 0.008 }\n",
      "t.txtpb");
  const WorldConfig c = world_config_from(s);
  EXPECT_DOUBLE_EQ(c.sensors.camera.rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(c.sensors.camera.phase_s, 0.0);
  EXPECT_DOUBLE_EQ(c.sensors.imu.phase_s, 0.002);
  EXPECT_DOUBLE_EQ(c.sensors.altimeter.phase_s, 0.004);
  EXPECT_DOUBLE_EQ(c.sensors.velocity.phase_s, 0.014);
  EXPECT_DOUBLE_EQ(c.sensors.encoders.phase_s, 0.005);
  EXPECT_DOUBLE_EQ(c.sensors.laser.phase_s, 0.003);
  EXPECT_DOUBLE_EQ(c.sensors.ground_truth.phase_s, 0.008);
}

TEST(ScenarioWorld, APhaseBeyondItsSensorsPeriodIsRefusedByTheWorld) {
  const scenario::Scenario s = scenario::parse_scenario(
      "name: \"t\"\nugvs { id: 1 }\nsensor_phases { encoder_s: 0.02 }\n", "t.txtpb");
  try {
    World world(world_config_from(s));
    FAIL() << "a 20 ms phase of a 100 Hz sensor was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.encoders.phase_s"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace coop::sim
