// WorldConfig validation: every bad value is refused with a message naming its field.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>

#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::add_ugv_at_axle;

const double kNan = std::numeric_limits<double>::quiet_NaN();

WorldConfig valid_config() {
  WorldConfig config;
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  add_ugv_at_axle(config, 2, {0.5, 0.0}, 0.0);
  config.obstacles.push_back({{2.0, 0.0}, 0.2});
  config.obstacles.push_back({{0.0, 2.0}, 0.3});
  return config;
}

TEST(WorldConfig, DefaultsAreValid) {
  EXPECT_NO_THROW(World{valid_config()});
  EXPECT_NO_THROW(World{WorldConfig{}});
}

TEST(WorldConfig, TouchingAtStartIsAllowed) {
  WorldConfig config = valid_config();
  config.obstacles[0].center_m = Eigen::Vector2d(0.5 + 0.065 + 0.2, 0.0);
  EXPECT_NO_THROW(World{config});
}

struct BadValue {
  const char* name;
  std::function<void(WorldConfig&)> mutate;
  const char* field;  // must appear in the message
};

void PrintTo(const BadValue& value, std::ostream* out) { *out << value.name; }

class RejectsBadValue : public ::testing::TestWithParam<BadValue> {};

TEST_P(RejectsBadValue, WithAMessageNamingTheField) {
  WorldConfig config = valid_config();
  GetParam().mutate(config);
  try {
    World world(config);
    FAIL() << "accepted a bad " << GetParam().field;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(GetParam().field), std::string::npos)
        << "message: " << error.what();
  }
}

const BadValue kBadValues[] = {
    {"NegativeMass", [](WorldConfig& c) { c.uav.params.mass_kg = -1.0; }, "uav.params.mass_kg"},
    {"ZeroInertia", [](WorldConfig& c) { c.uav.params.inertia_kg_m2.y() = 0.0; },
     "uav.params.inertia_kg_m2.y"},
    {"NanArm", [](WorldConfig& c) { c.uav.params.arm_length_m = kNan; }, "uav.params.arm_length_m"},
    {"ZeroMotorTimeConstant", [](WorldConfig& c) { c.uav.params.motor_time_constant_up_s = 0.0; },
     "uav.params.motor_time_constant_up_s"},
    {"NegativeDrag", [](WorldConfig& c) { c.uav.params.linear_drag_n_s_m.z() = -0.1; },
     "uav.params.linear_drag_n_s_m.z"},
    {"CannotLiftItsWeight", [](WorldConfig& c) { c.uav.params.max_rotor_speed_rad_s = 400.0; },
     "uav.params.max_rotor_speed_rad_s"},
    {"UavBelowGround", [](WorldConfig& c) { c.uav.position_m.z() = -0.1; }, "uav.position_m.z"},
    {"NanUavPosition", [](WorldConfig& c) { c.uav.position_m.x() = kNan; }, "uav.position_m"},
    {"ZeroPhysicsRate", [](WorldConfig& c) { c.physics_hz = 0.0; }, "physics_hz"},
    {"NanGravity", [](WorldConfig& c) { c.gravity_m_s2 = kNan; }, "gravity_m_s2"},
    {"ZeroCommandTimeout", [](WorldConfig& c) { c.command_timeout_s = 0.0; }, "command_timeout_s"},
    {"ZeroImuRate", [](WorldConfig& c) { c.sensors.imu.rate_hz = 0.0; }, "sensors.imu.rate_hz"},
    {"NegativeCameraRate", [](WorldConfig& c) { c.sensors.camera.rate_hz = -30.0; },
     "sensors.camera.rate_hz"},
    {"NanAltimeterRate", [](WorldConfig& c) { c.sensors.altimeter.rate_hz = kNan; },
     "sensors.altimeter.rate_hz"},
    {"LaserFasterThanPhysics", [](WorldConfig& c) { c.sensors.laser.rate_hz = 2000.0; },
     "sensors.laser.rate_hz"},
    {"ZeroEncoderRate", [](WorldConfig& c) { c.sensors.encoders.rate_hz = 0.0; },
     "sensors.encoders.rate_hz"},
    {"ZeroVelocityRate", [](WorldConfig& c) { c.sensors.velocity.rate_hz = 0.0; },
     "sensors.velocity.rate_hz"},
    {"ZeroGroundTruthRate", [](WorldConfig& c) { c.sensors.ground_truth.rate_hz = 0.0; },
     "sensors.ground_truth.rate_hz"},
    {"NegativeGyroNoise",
     [](WorldConfig& c) { c.sensors.imu.gyro_noise_density_rad_s_sqrt_hz = -1.0; },
     "sensors.imu.gyro_noise_density_rad_s_sqrt_hz"},
    {"MissProbabilityAboveOne", [](WorldConfig& c) { c.sensors.camera.miss_probability = 1.5; },
     "sensors.camera.miss_probability"},
    {"ZeroImageWidth", [](WorldConfig& c) { c.sensors.camera.width_px = 0; },
     "sensors.camera.width_px"},
    {"ZeroFocalLength", [](WorldConfig& c) { c.sensors.camera.fx_px = 0.0; },
     "sensors.camera.fx_px"},
    {"MirrorCameraRotation",
     [](WorldConfig& c) { c.sensors.camera.R_BC = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal(); },
     "sensors.camera.R_BC"},
    {"TooManyCameraPoints", [](WorldConfig& c) { c.sensors.camera.max_points = 200; },
     "sensors.camera.max_points"},
    {"ZeroLaserRays", [](WorldConfig& c) { c.sensors.laser.rays = 0; }, "sensors.laser.rays"},
    {"TooManyLaserRays", [](WorldConfig& c) { c.sensors.laser.rays = 1000; }, "sensors.laser.rays"},
    {"LaserRangeMaxBelowMin", [](WorldConfig& c) { c.sensors.laser.range_max_m = 0.01; },
     "sensors.laser.range_max_m"},
    {"LaserFovAboveFullCircle", [](WorldConfig& c) { c.sensors.laser.fov_rad = 7.0; },
     "sensors.laser.fov_rad"},
    {"NegativeWindSigma", [](WorldConfig& c) { c.wind.turbulence_sigma_m_s = -0.1; },
     "wind.turbulence_sigma_m_s"},
    {"NanWindMean", [](WorldConfig& c) { c.wind.mean_m_s.y() = kNan; }, "wind.mean_m_s"},
    {"ZeroGustDuration", [](WorldConfig& c) { c.wind.gust_duration_s = 0.0; },
     "wind.gust_duration_s"},
    {"NonPositiveRobotRadius", [](WorldConfig& c) { c.ugv_params.body_radius_m = -0.065; },
     "ugv_params.body_radius_m"},
    {"ZeroWheelRadius", [](WorldConfig& c) { c.ugv_params.wheel_radius_m = 0.0; },
     "ugv_params.wheel_radius_m"},
    {"ZeroFeatureOffset", [](WorldConfig& c) { c.ugv_params.feature_offset_m = 0.0; },
     "ugv_params.feature_offset_m"},
    {"ZeroWheelAcceleration", [](WorldConfig& c) { c.ugv_params.max_wheel_accel_rad_s2 = 0.0; },
     "ugv_params.max_wheel_accel_rad_s2"},
    {"NonPositiveObstacleRadius", [](WorldConfig& c) { c.obstacles[1].radius_m = 0.0; },
     "obstacles[1].radius_m"},
    {"NanObstacleCentre", [](WorldConfig& c) { c.obstacles[0].center_m.x() = kNan; },
     "obstacles[0].center_m"},
    {"ObstaclesOverlap",
     [](WorldConfig& c) { c.obstacles[1].center_m = Eigen::Vector2d(2.3, 0.0); },
     "obstacles[1]: overlaps obstacles[0]"},
    {"ObstacleOverlapsRobot",
     [](WorldConfig& c) { c.obstacles[0].center_m = Eigen::Vector2d(0.5, 0.2); },
     "ugvs[1].position_m: overlaps obstacles[0] at start"},
    {"RobotsOverlap",
     [](WorldConfig& c) {
       c.ugvs[1].position_m = c.ugvs[0].position_m + Eigen::Vector2d(0.1, 0.0);
     },
     "ugvs[1].position_m: overlaps ugvs[0] at start"},
    {"DuplicateUgvId", [](WorldConfig& c) { c.ugvs[1].id = c.ugvs[0].id; }, "ugvs[1].id"},
    {"NanUgvHeading", [](WorldConfig& c) { c.ugvs[0].heading_rad = kNan; }, "ugvs[0].heading_rad"},
    {"InfiniteUgvPosition",
     [](WorldConfig& c) { c.ugvs[1].position_m.y() = std::numeric_limits<double>::infinity(); },
     "ugvs[1].position_m"},
    {"CameraPhaseOfAWholePeriod", [](WorldConfig& c) { c.sensors.camera.phase_s = 1.0 / 30.0; },
     "sensors.camera.phase_s: must be below the sensor's period"},
    {"NegativeImuPhase", [](WorldConfig& c) { c.sensors.imu.phase_s = -0.001; },
     "sensors.imu.phase_s"},
    {"NanEncoderPhase", [](WorldConfig& c) { c.sensors.encoders.phase_s = kNan; },
     "sensors.encoders.phase_s"},
};

INSTANTIATE_TEST_SUITE_P(WorldConfig, RejectsBadValue, ::testing::ValuesIn(kBadValues),
                         [](const ::testing::TestParamInfo<BadValue>& info) {
                           return std::string(info.param.name);
                         });

TEST(WorldConfig, DisabledSensorIsNotValidated) {
  WorldConfig config = valid_config();
  config.sensors.laser.enabled = false;
  config.sensors.laser.rate_hz = 0.0;
  EXPECT_NO_THROW(World{config});
}

}  // namespace
}  // namespace coop::sim
