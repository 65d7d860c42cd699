// Autopilot pieces without the closed loop: configuration validation, the mixer (against the
// simulator's forward model), input validation, freshness and modes.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "autopilot.hpp"
#include "coop/sim/quadrotor.hpp"
#include "x_mixer.hpp"

namespace coop::uav {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string error_of(const std::function<void(AutopilotConfig&)>& edit) {
  AutopilotConfig c;
  edit(c);
  try {
    Autopilot autopilot(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

TEST(AutopilotConfig, DefaultsAreValid) { EXPECT_NO_THROW(validate(AutopilotConfig{})); }

TEST(AutopilotConfig, BadFieldsAreRefusedByName) {
  struct Case {
    const char* field;
    std::function<void(AutopilotConfig&)> edit;
  };
  const Case cases[] = {
      {"airframe.mass_kg", [](AutopilotConfig& c) { c.airframe.mass_kg = 0.0; }},
      {"airframe.inertia_kg_m2", [](AutopilotConfig& c) { c.airframe.inertia_kg_m2.y() = kNaN; }},
      {"airframe.min_rotor_speed_rad_s",
       [](AutopilotConfig& c) { c.airframe.min_rotor_speed_rad_s = -1.0; }},
      {"gains.velocity_p_1_s", [](AutopilotConfig& c) { c.gains.velocity_p_1_s.x() = 0.0; }},
      {"gains.velocity_i_1_s2", [](AutopilotConfig& c) { c.gains.velocity_i_1_s2.z() = -1.0; }},
      {"gains.reference_bandwidth_rad_s",
       [](AutopilotConfig& c) { c.gains.reference_bandwidth_rad_s = 0.0; }},
      {"gains.rate_p_1_s", [](AutopilotConfig& c) { c.gains.rate_p_1_s.z() = kNaN; }},
      {"gains.position_p_1_s", [](AutopilotConfig& c) { c.gains.position_p_1_s = -0.1; }},
      {"limits.max_position_error_m",
       [](AutopilotConfig& c) { c.limits.max_position_error_m = 0.0; }},
      {"limits.max_tilt_rad", [](AutopilotConfig& c) { c.limits.max_tilt_rad = 1.5; }},
      {"limits.max_thrust_fraction",
       [](AutopilotConfig& c) { c.limits.max_thrust_fraction = 0.3; }},  // cannot lift 1.2 g
      {"limits.max_rate_rad_s", [](AutopilotConfig& c) { c.limits.max_rate_rad_s.x() = 0.0; }},
      {"timeouts.command_s", [](AutopilotConfig& c) { c.timeouts.command_s = 0.0; }},
      {"bounds.max_height_m", [](AutopilotConfig& c) { c.bounds.max_height_m = -5.0; }},
  };
  for (const Case& c : cases) {
    const std::string message = error_of(c.edit);
    EXPECT_NE(message.find(std::string("AutopilotConfig.") + c.field), std::string::npos)
        << c.field << ": got '" << message << "'";
  }
}

// --- mixer -------------------------------------------------------------------------------------

TEST(XMixer, MatchesTheSimulatorsRotorLayout) {
  // A feasible wrench: the mixer's rotor speeds produce exactly that wrench in the simulator's
  // independent forward model (same X layout, spin directions and order FR, RL, FL, RR).
  const AirframeParams a;
  const XMixer mixer(a);
  const coop::sim::QuadrotorParams p;
  const double thrust_n = 11.0;
  const Eigen::Vector3d torque(0.05, -0.08, 0.01);
  MixerResult r;
  const RotorSpeeds w = mixer.mix(thrust_n, torque, &r);
  EXPECT_FALSE(r.saturated);
  const coop::sim::RotorWrench wrench = coop::sim::rotor_wrench(p, w);
  EXPECT_NEAR(wrench.thrust_n, thrust_n, 1e-9);
  EXPECT_NEAR((wrench.torque_n_m - torque).norm(), 0.0, 1e-12);
  EXPECT_NEAR(mixer.hover_speed_rad_s(), coop::sim::hover_rotor_speed_rad_s(p, 9.81), 1e-9);
}

TEST(XMixer, YawGivesWayFirst) {
  const XMixer mixer{AirframeParams{}};
  MixerResult r;
  const RotorSpeeds w = mixer.mix(9.81, Eigen::Vector3d(0.0, 0.0, 1.0), &r);
  EXPECT_TRUE(r.saturated);
  EXPECT_LT(r.yaw_scale, 1.0);
  EXPECT_EQ(r.roll_pitch_scale, 1.0);
  double thrust_n = 0.0;
  Eigen::Vector3d torque;
  mixer.wrench(w, &thrust_n, &torque);
  EXPECT_NEAR(thrust_n, 9.81, 1e-9);  // thrust kept
  EXPECT_GT(torque.z(), 0.0);         // as much yaw as fits, same sign
  for (double s : w) {
    EXPECT_GE(s, 0.0);
    EXPECT_LE(s, AirframeParams{}.max_rotor_speed_rad_s);
  }
}

TEST(XMixer, RollPitchKeepsPriorityOverThrust) {
  // Near full thrust a strong roll torque does not fit: the collective is lowered to keep it.
  const AirframeParams a;
  const XMixer mixer(a);
  MixerResult r;
  const double thrust_n = 0.98 * mixer.max_total_thrust_n();
  const Eigen::Vector3d torque(0.5, 0.0, 0.0);
  const RotorSpeeds w = mixer.mix(thrust_n, torque, &r);
  EXPECT_TRUE(r.saturated);
  EXPECT_EQ(r.roll_pitch_scale, 1.0);
  EXPECT_LT(r.thrust_shift_n, 0.0);
  double produced_thrust = 0.0;
  Eigen::Vector3d produced_torque;
  mixer.wrench(w, &produced_thrust, &produced_torque);
  EXPECT_NEAR(produced_torque.x(), 0.5, 1e-9);
  EXPECT_NEAR(produced_thrust, thrust_n + r.thrust_shift_n, 1e-9);
}

TEST(XMixer, TooMuchRollPitchIsScaledKeepingItsDirection) {
  const XMixer mixer{AirframeParams{}};
  MixerResult r;
  const Eigen::Vector3d torque(30.0, -20.0, 0.0);
  const RotorSpeeds w = mixer.mix(9.81, torque, &r);
  EXPECT_LT(r.roll_pitch_scale, 1.0);
  double thrust_n = 0.0;
  Eigen::Vector3d produced;
  mixer.wrench(w, &thrust_n, &produced);
  EXPECT_NEAR(produced.x() / produced.y(), torque.x() / torque.y(), 1e-9);
}

// --- inputs ------------------------------------------------------------------------------------

ImuSample level_imu(double t) {
  ImuSample s;
  s.stamp_s = t;
  return s;
}

TEST(AutopilotInputs, NonFiniteAndAbsurdSamplesAreRefusedAndCounted) {
  Autopilot ap{AutopilotConfig{}};
  ImuSample imu = level_imu(1.0);
  imu.attitude.x() = kNaN;
  EXPECT_EQ(ap.set_imu(imu), InputResult::kNonFinite);
  imu = level_imu(1.0);
  imu.angular_velocity_rad_s.x() = 100.0;
  EXPECT_EQ(ap.set_imu(imu), InputResult::kOutOfRange);
  imu = level_imu(1.0);
  imu.attitude.coeffs() *= 2.0;  // far from unit
  EXPECT_EQ(ap.set_imu(imu), InputResult::kOutOfRange);
  EXPECT_EQ(ap.set_velocity({1.0, Eigen::Vector3d(kNaN, 0.0, 0.0)}), InputResult::kNonFinite);
  EXPECT_EQ(ap.set_velocity({1.0, Eigen::Vector3d(300.0, 0.0, 0.0)}), InputResult::kOutOfRange);
  EXPECT_EQ(ap.set_altimeter({1.0, -0.5}), InputResult::kOutOfRange);
  EXPECT_EQ(ap.set_altimeter({kNaN, 1.0}), InputResult::kNonFinite);
  VelocityCommand c;
  c.stamp_s = 1.0;
  c.velocity_m_s = Eigen::Vector3d(0.0, kNaN, 0.0);
  EXPECT_EQ(ap.set_command(c), InputResult::kNonFinite);
  c.velocity_m_s = Eigen::Vector3d(100.0, 0.0, 0.0);
  EXPECT_EQ(ap.set_command(c), InputResult::kOutOfRange);
  c.velocity_m_s.setZero();
  c.valid_for_s = -1.0;
  EXPECT_EQ(ap.set_command(c), InputResult::kOutOfRange);
  c.valid_for_s = 0.0;
  c.yaw_rate_rad_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ap.set_command(c), InputResult::kNonFinite);
  EXPECT_EQ(ap.rejected().imu, 3u);
  EXPECT_EQ(ap.rejected().velocity, 2u);
  EXPECT_EQ(ap.rejected().altimeter, 2u);
  EXPECT_EQ(ap.rejected().command, 4u);
  EXPECT_EQ(ap.rejected().total(), 11u);
  // Nothing was applied: the autopilot still waits for its first IMU and velocity samples.
  EXPECT_FALSE(ap.step(1.0).valid);
}

TEST(AutopilotInputs, OutOfOrderSamplesAreRefused) {
  Autopilot ap{AutopilotConfig{}};
  EXPECT_EQ(ap.set_imu(level_imu(2.0)), InputResult::kAccepted);
  EXPECT_EQ(ap.set_imu(level_imu(1.0)), InputResult::kOutOfOrder);
  VelocityCommand c;
  c.stamp_s = 2.0;
  EXPECT_EQ(ap.set_command(c), InputResult::kAccepted);
  c.stamp_s = 1.5;
  EXPECT_EQ(ap.set_command(c), InputResult::kOutOfOrder);
  c.stamp_s = 2.0;  // the same stamp again (e.g. a standby controller taking over) is fine
  EXPECT_EQ(ap.set_command(c), InputResult::kAccepted);
}

/// Feeds a steady, plausible hover sequence at 250 Hz; `junk(t)` may inject more samples.
void fly_open_loop(Autopilot& ap, const std::function<void(Autopilot&, double)>& junk,
                   std::vector<AutopilotOutput>& outputs) {
  for (int k = 1; k <= 500; ++k) {
    const double t = 0.004 * k;
    ImuSample imu = level_imu(t);
    imu.attitude =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * std::sin(t), Eigen::Vector3d::UnitX()));
    imu.angular_velocity_rad_s = Eigen::Vector3d(0.01 * std::cos(t), 0.0, 0.0);
    ap.set_imu(imu);
    if (k % 5 == 0) {
      ap.set_velocity({t, Eigen::Vector3d(0.1 * std::sin(t), 0.0, 0.0)});
      ap.set_altimeter({t, 1.5 + 0.01 * std::cos(t)});
    }
    VelocityCommand c;
    c.stamp_s = t;
    c.velocity_m_s = Eigen::Vector3d(0.5, 0.0, 0.0);
    ap.set_command(c);
    if (junk) {
      junk(ap, t);
    }
    outputs.push_back(ap.step(t));
  }
}

TEST(AutopilotInputs, RefusedSamplesAreNeverApplied) {
  AutopilotConfig config;
  Autopilot clean(config);
  Autopilot dirty(config);
  std::vector<AutopilotOutput> a;
  std::vector<AutopilotOutput> b;
  fly_open_loop(clean, {}, a);
  fly_open_loop(
      dirty,
      [](Autopilot& ap, double t) {
        ImuSample imu;
        imu.stamp_s = t + 0.001;
        imu.angular_velocity_rad_s = Eigen::Vector3d(kNaN, 0.0, 0.0);
        ap.set_imu(imu);
        ap.set_velocity({t + 0.001, Eigen::Vector3d(0.0, 0.0, 1e6)});
        ap.set_altimeter({t + 0.001, kNaN});
        VelocityCommand c;
        c.stamp_s = t + 0.001;
        c.velocity_m_s = Eigen::Vector3d(kNaN, 0.0, 0.0);
        ap.set_command(c);
      },
      b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t r = 0; r < 4; ++r) {
      ASSERT_EQ(a[i].rotor_speed_rad_s[r], b[i].rotor_speed_rad_s[r]) << "step " << i;
    }
  }
  EXPECT_EQ(dirty.rejected().total(), 4u * 500u);
  EXPECT_EQ(clean.rejected().total(), 0u);
}

// --- freshness and modes -----------------------------------------------------------------------

TEST(AutopilotModes, WaitsForImuAndVelocityBeforeAnyOutput) {
  Autopilot ap{AutopilotConfig{}};
  EXPECT_FALSE(ap.step(0.0).valid);
  ap.set_imu(level_imu(0.0));
  EXPECT_FALSE(ap.step(0.004).valid);
  EXPECT_EQ(ap.output().mode, AutopilotMode::kWaitingForSensors);
  ap.set_velocity({0.004, Eigen::Vector3d::Zero()});
  EXPECT_TRUE(ap.step(0.008).valid);
  EXPECT_EQ(ap.output().mode, AutopilotMode::kHoverNoCommand);
}

TEST(AutopilotModes, CommandValidityFollowsValidForOrTheDefaultTimeout) {
  AutopilotConfig config;
  CommandGate gate(config.limits, config.timeouts, config.bounds);
  VelocityCommand c;
  c.stamp_s = 1.0;
  ASSERT_EQ(gate.set(c), InputResult::kAccepted);
  EXPECT_TRUE(gate.update(1.2));  // default 0.2 s
  EXPECT_FALSE(gate.update(1.21));
  EXPECT_EQ(gate.stale_events(), 1u);
  c.stamp_s = 2.0;
  c.valid_for_s = 0.05;
  ASSERT_EQ(gate.set(c), InputResult::kAccepted);
  EXPECT_TRUE(gate.update(2.05));
  EXPECT_FALSE(gate.update(2.06));
  EXPECT_EQ(gate.stale_events(), 2u);
}

TEST(AutopilotModes, CommandIsClampedToTheSpeedLimits) {
  AutopilotConfig config;
  CommandGate gate(config.limits, config.timeouts, config.bounds);
  VelocityCommand c;
  c.velocity_m_s = Eigen::Vector3d(3.0, 4.0, -5.0);  // 5 m/s horizontal, plausible
  c.yaw_rate_rad_s = -3.0;
  ASSERT_EQ(gate.set(c), InputResult::kAccepted);
  const Eigen::Vector3d v = gate.clamped_velocity_m_s();
  EXPECT_NEAR(v.head<2>().norm(), config.limits.max_horizontal_speed_m_s, 1e-12);
  EXPECT_NEAR(v.x() / v.y(), 0.75, 1e-12);  // direction kept
  EXPECT_EQ(v.z(), -config.limits.max_vertical_speed_m_s);
  EXPECT_EQ(gate.clamped_yaw_rate_rad_s(), -config.limits.max_yaw_rate_rad_s);
}

TEST(AutopilotModes, StaleImuGivesEqualRotorSpeedsAtHoverThrust) {
  Autopilot ap{AutopilotConfig{}};
  ap.set_imu(level_imu(0.0));
  ap.set_velocity({0.0, Eigen::Vector3d::Zero()});
  ap.step(0.0);
  const AutopilotOutput& o = ap.step(0.2);  // IMU 0.2 s old > 0.05 s
  EXPECT_TRUE(o.valid);
  EXPECT_EQ(o.mode, AutopilotMode::kOpenLoopNoImu);
  EXPECT_FALSE(o.imu_fresh);
  for (double w : o.rotor_speed_rad_s) {
    EXPECT_NEAR(w, XMixer(AirframeParams{}).hover_speed_rad_s(), 1e-6);
  }
  EXPECT_EQ(ap.stale_events(), 2u);  // the IMU and the velocity sensor went stale
}

TEST(AutopilotModes, StaleVelocitySensorHoldsAttitudeAndThrust) {
  Autopilot ap{AutopilotConfig{}};
  ap.set_velocity({0.0, Eigen::Vector3d::Zero()});
  for (int k = 0; k <= 100; ++k) {
    ap.set_imu(level_imu(0.004 * k));
    ap.step(0.004 * k);
  }
  const AutopilotOutput& o = ap.output();
  EXPECT_EQ(o.mode, AutopilotMode::kHoldNoVelocity);
  EXPECT_NEAR(o.tilt_setpoint_rad, 0.0, 1e-9);
  EXPECT_GE(ap.stale_events(), 1u);
}

TEST(AutopilotInputs, CommandStampedFarPastTheLatestStepIsRefused) {
  // Accepted, it would stay fresh that long and shut out every honest command stamped before it.
  const AutopilotConfig config;
  CommandGate gate(config.limits, config.timeouts, config.bounds);
  VelocityCommand c;
  c.stamp_s = 1e6;
  EXPECT_EQ(gate.set(c), InputResult::kAccepted) << "no step yet: nothing to compare with";
  CommandGate stepped(config.limits, config.timeouts, config.bounds);
  stepped.update(5.0);
  EXPECT_EQ(stepped.set(c), InputResult::kOutOfRange);
  c.stamp_s = 5.5;
  EXPECT_EQ(stepped.set(c), InputResult::kAccepted);
  EXPECT_TRUE(stepped.update(5.6)) << "the honest command is applied";
}

}  // namespace
}  // namespace coop::uav
