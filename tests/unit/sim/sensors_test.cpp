// IMU, altimeter, velocity sensor, encoders, and sensor scheduling.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coop/sim/sensors.hpp"
#include "coop/sim/world.hpp"
#include "test_worlds.hpp"

namespace coop::sim {
namespace {

using testing::add_ugv_at_axle;
using testing::drive_all;
using testing::hold_hover;
using testing::quiet_config;

TEST(Sensors, EachSensorSamplesAtItsOwnRate) {
  WorldConfig config;  // default rates, realistic noise
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  add_ugv_at_axle(config, 2, {1.0, 0.0}, 0.0);
  World world(config);
  int imu = 0, altimeter = 0, velocity = 0, camera = 0, truth = 0, encoders = 0, scans = 0;
  for (int k = 0; k < 2000; ++k) {  // 2 s
    const StepOutput& out = world.step();
    imu += out.imu.fresh;
    altimeter += out.altimeter.fresh;
    velocity += out.velocity.fresh;
    camera += out.camera.fresh;
    truth += out.ground_truth.fresh;
    for (const UgvOutput& ugv : out.ugvs) {
      encoders += ugv.encoders.fresh;
      scans += ugv.scan.fresh;
    }
  }
  EXPECT_EQ(imu, 400);
  EXPECT_EQ(altimeter, 100);
  EXPECT_EQ(velocity, 100);
  EXPECT_EQ(camera, 60);
  EXPECT_EQ(truth, 200);
  EXPECT_EQ(encoders, 2 * 200);
  EXPECT_EQ(scans, 2 * 20);
}

TEST(Sensors, SampleClockHasNoDrift) {
  SampleClock clock(30.0, 1000.0);
  std::uint64_t samples = 0;
  for (std::uint64_t step = 1; step <= 3600000; ++step) {  // one simulated hour
    samples += clock.due(step);
  }
  EXPECT_EQ(samples, 108000U);
}

TEST(Sensors, APhaseShiftsEverySampleByWholeStepsAndKeepsTheRate) {
  SampleClock plain(100.0, 1000.0);
  SampleClock shifted(100.0, 1000.0, 0.0032);  // 3.2 steps: rounded to 3
  std::vector<std::uint64_t> a;
  std::vector<std::uint64_t> b;
  for (std::uint64_t step = 1; step <= 1000; ++step) {
    if (plain.due(step)) a.push_back(step);
    if (shifted.due(step)) b.push_back(step);
  }
  ASSERT_EQ(a.size(), 100U);
  ASSERT_EQ(b.size(), 99U);  // the hundredth falls at step 1003
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(b[i], a[i] + 3) << i;
  }
}

// Staggered phases: the camera samples alone, in a physics step where no other sensor does.
TEST(Sensors, StaggeredPhasesKeepTheCameraStepFreeOfOtherSensors) {
  WorldConfig config;
  add_ugv_at_axle(config, 1, {0.0, 0.0}, 0.0);
  config.sensors.camera.rate_hz = 100.0;
  config.sensors.imu.phase_s = 0.002;
  config.sensors.altimeter.phase_s = 0.004;
  config.sensors.velocity.phase_s = 0.014;
  config.sensors.encoders.phase_s = 0.005;
  config.sensors.laser.phase_s = 0.003;
  config.sensors.ground_truth.phase_s = 0.008;
  World world(config);
  int camera = 0;
  int others = 0;
  for (int k = 0; k < 1000; ++k) {
    const StepOutput& out = world.step();
    bool other = out.imu.fresh || out.altimeter.fresh || out.velocity.fresh ||
                 out.ground_truth.fresh || out.ugvs[0].encoders.fresh || out.ugvs[0].scan.fresh;
    others += other ? 1 : 0;
    if (out.camera.fresh) {
      ++camera;
      EXPECT_FALSE(other) << "step " << k;
    }
  }
  EXPECT_EQ(camera, 100);
  EXPECT_GT(others, 300);  // imu 200 Hz, encoders and ground truth 100 Hz, ... all sampled
}

TEST(Sensors, IdealSensorsReadTheTruth) {
  WorldConfig config = quiet_config();
  config.uav.position_m = Eigen::Vector3d(0.2, 0.1, 1.5);
  config.uav.yaw_rad = 0.3;
  World world(config);
  for (int k = 0; k < 1000; ++k) {
    hold_hover(world);
    const StepOutput& out = world.step();
    const QuadrotorState& truth = world.uav_state();
    if (out.imu.fresh) {
      ASSERT_EQ(out.imu.sample.attitude.coeffs(), truth.attitude.coeffs());
      ASSERT_EQ(out.imu.sample.angular_velocity_rad_s, truth.angular_velocity_rad_s);
      ASSERT_NEAR((out.imu.sample.specific_force_m_s2 - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.0,
                  1e-9);
    }
    if (out.altimeter.fresh) {
      ASSERT_EQ(out.altimeter.sample.height_m, truth.position_m.z());
    }
    if (out.velocity.fresh) {
      ASSERT_EQ(out.velocity.sample.velocity_m_s, truth.velocity_m_s);
    }
  }
}

TEST(Sensors, AccelerometerReadsOneGOnTheGround) {
  WorldConfig config = quiet_config();
  config.uav.position_m.z() = 0.0;
  config.uav.start_at_hover_speed = false;
  World world(config);
  Imu last;
  for (int k = 0; k < 100; ++k) {
    const StepOutput& out = world.step();
    if (out.imu.fresh) {
      last = out.imu.sample;
    }
  }
  EXPECT_NEAR((last.specific_force_m_s2 - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.0, 1e-12);
}

TEST(Sensors, ImuGyroCarriesItsBias) {
  ImuConfig config;
  ImuModel imu(config, 21);
  QuadrotorState still;
  Imu sample;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    imu.sample(still, Eigen::Vector3d::Zero(), 9.81, 0.0, sample);
    sum += sample.angular_velocity_rad_s;
  }
  const Eigen::Vector3d mean = sum / n;
  // Turn-on bias ~ 0.0087 rad/s per axis; white noise averages to 0.0048 / sqrt(n).
  EXPECT_GT(imu.gyro_bias_rad_s().norm(), 1e-3);
  EXPECT_LT((mean - imu.gyro_bias_rad_s()).norm(), 5e-4);
}

TEST(Sensors, ImuNoiseIsZeroWhenDisabled) {
  ImuModel imu(SensorsConfig{}.without_noise().imu, 21);
  QuadrotorState still;
  Imu sample;
  for (int k = 0; k < 100; ++k) {
    imu.sample(still, Eigen::Vector3d::Zero(), 9.81, 0.0, sample);
    ASSERT_EQ(sample.angular_velocity_rad_s.norm(), 0.0);
    ASSERT_EQ(sample.specific_force_m_s2, Eigen::Vector3d(0.0, 0.0, 9.81));
  }
}

TEST(Sensors, EncodersAccumulateTheWheelAngles) {
  WorldConfig config = quiet_config();
  add_ugv_at_axle(config, 4, {0.0, 0.0}, 0.0);
  World world(config);
  WheelEncoders last;
  for (int k = 0; k < 2000; ++k) {
    drive_all(world, 10.0, -5.0);
    const StepOutput& out = world.step();
    if (out.ugvs[0].encoders.fresh) {
      last = out.ugvs[0].encoders.sample;
    }
  }
  // Ramps at the acceleration limit (47.6 rad/s^2), then constant: angle = w t - w^2 / (2 a).
  const double a = config.ugv_params.max_wheel_accel_rad_s2;
  EXPECT_NEAR(last.left_angle_rad, 10.0 * 2.0 - 100.0 / (2.0 * a), 1e-9);
  EXPECT_NEAR(last.right_angle_rad, -5.0 * 2.0 + 25.0 / (2.0 * a), 1e-9);
  EXPECT_EQ(last.left_rate_rad_s, 10.0);
  EXPECT_EQ(last.robot_id, 4U);
}

TEST(Sensors, EncoderAnglesAreQuantizedToTicks) {
  EncoderConfig config;
  config.rate_sigma_rad_s = 0.0;
  EncoderModel encoder(config, 1);
  WheelEncoders out;
  const double tick = 2.0 * 3.14159265358979323846 / 2765.0;
  encoder.sample(10.5 * tick, -3.2 * tick, 1.0, 2.0, 1, 0.0, out);
  EXPECT_NEAR(out.left_angle_rad, 10.0 * tick, 1e-15);
  EXPECT_NEAR(out.right_angle_rad, -4.0 * tick, 1e-15);
}

}  // namespace
}  // namespace coop::sim
