// The autopilot flying the simulator's quadrotor (coop_sim_model World at 1 kHz physics, its
// rotor dynamics, wind and sensor models): step responses, hover under wind, limits, stale
// command, invalid inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "autopilot.hpp"
#include "flight.hpp"

namespace coop::uav {
namespace {

using testing::Flight;
using testing::FlightOptions;
using testing::FlightSample;

constexpr double kPi = 3.14159265358979323846;

struct StepCase {
  const char* name;
  int axis;
  double control_hz;
  double tick_hz;
  bool noise;
};

struct StepFigures {
  double settle_s = 0.0;    ///< last exit from the +-5 % band, after the step
  double overshoot = 0.0;   ///< (peak - 1) / 1
  double cross_axis = 0.0;  ///< largest |v| on the other axes after the step, m/s
};

StepFigures step_response(const StepCase& c) {
  FlightOptions o;
  o.control_hz = c.control_hz;
  o.tick_hz = c.tick_hz;
  o.noise = c.noise;
  o.seed = 7;
  Flight flight(o);
  constexpr double kStepAt = 3.0;
  constexpr double kEnd = 8.0;
  StepFigures f;
  double last_outside = kStepAt;
  double peak = 0.0;
  flight.run(
      kEnd,
      [&](double t, VelocityCommand& cmd) {
        cmd.velocity_m_s.setZero();
        if (t >= kStepAt) {
          cmd.velocity_m_s(c.axis) = 1.0;
        }
        return true;
      },
      [&](const FlightSample& s) {
        if (s.t_s < kStepAt) {
          return;
        }
        const Eigen::Vector3d& v = s.truth->velocity_m_s;
        peak = std::max(peak, v(c.axis));
        if (std::abs(v(c.axis) - 1.0) > 0.05) {
          last_outside = s.t_s;
        }
        for (int a = 0; a < 3; ++a) {
          if (a != c.axis) {
            f.cross_axis = std::max(f.cross_axis, std::abs(v(a)));
          }
        }
      });
  f.settle_s = last_outside - kStepAt;
  f.overshoot = peak - 1.0;
  return f;
}

class AutopilotStep : public ::testing::TestWithParam<StepCase> {};

TEST_P(AutopilotStep, OneMeterPerSecondSettlesWithin1p5sUnder20PercentOvershoot) {
  const StepCase& c = GetParam();
  const StepFigures f = step_response(c);
  std::printf("[step %s] settle (5%% band) %.3f s, overshoot %.1f %%, cross-axis %.3f m/s\n",
              c.name, f.settle_s, 100.0 * f.overshoot, f.cross_axis);
  RecordProperty("settle_s", std::to_string(f.settle_s));
  RecordProperty("overshoot_percent", std::to_string(100.0 * f.overshoot));
  EXPECT_LT(f.settle_s, 1.5);
  EXPECT_LT(f.overshoot, 0.20);
  EXPECT_LT(f.cross_axis, 0.2);
}

INSTANTIATE_TEST_SUITE_P(Axes, AutopilotStep,
                         ::testing::Values(StepCase{"x_250Hz_ideal", 0, 250.0, 0.0, false},
                                           StepCase{"y_250Hz_ideal", 1, 250.0, 0.0, false},
                                           StepCase{"z_250Hz_ideal", 2, 250.0, 0.0, false},
                                           StepCase{"x_250Hz_noisy", 0, 250.0, 0.0, true},
                                           StepCase{"y_250Hz_noisy", 1, 250.0, 0.0, true},
                                           StepCase{"z_250Hz_noisy", 2, 250.0, 0.0, true},
                                           StepCase{"x_100Hz_tick_noisy", 0, 100.0, 100.0, true},
                                           StepCase{"y_100Hz_tick_noisy", 1, 100.0, 100.0, true},
                                           StepCase{"z_100Hz_tick_noisy", 2, 100.0, 100.0, true}),
                         [](const ::testing::TestParamInfo<StepCase>& info) {
                           return std::string(info.param.name);
                         });

coop::sim::WindConfig moderate_gusty_wind() {
  coop::sim::WindConfig w;
  w.mean_m_s = Eigen::Vector3d(0.5, 0.0, 0.0);
  w.turbulence_sigma_m_s = 0.2;
  w.turbulence_time_constant_s = 2.0;
  w.gust_rate_hz = 0.1;
  w.gust_peak_m_s = 1.0;
  w.gust_duration_s = 2.0;
  return w;
}

struct HoverFigures {
  double max_drift_m = 0.0;         ///< largest |p(t) - p(0)| over the run, truth
  double final_drift_m = 0.0;       ///< |p(end) - p(0)|
  double max_attributable_m = 0.0;  ///< largest drift not explained by the velocity sensor
  double sensor_floor_m = 0.0;      ///< largest |integrated velocity-sensor error|, horizontal
  double max_wind_m_s = 0.0;
};

/// 30 s of zero command in gusty wind. The "attributable" drift removes, horizontally, the
/// integrated velocity-sensor error (which no velocity-hold loop can see); vertically the
/// altimeter holds the height, so it is the raw drift.
HoverFigures hover(double control_hz, double tick_hz, bool noise, std::uint64_t seed) {
  FlightOptions o;
  o.control_hz = control_hz;
  o.tick_hz = tick_hz;
  o.noise = noise;
  o.seed = seed;
  o.wind = moderate_gusty_wind();
  Flight flight(o);
  const Eigen::Vector3d start = flight.world().uav_state().position_m;
  HoverFigures f;
  flight.run(
      30.0,
      [](double, VelocityCommand& cmd) {
        cmd.velocity_m_s.setZero();
        return true;
      },
      [&](const FlightSample& s) {
        const Eigen::Vector3d d = s.truth->position_m - start;
        const Eigen::Vector3d& n = flight.integrated_velocity_error_m();
        Eigen::Vector3d attributable = d;
        attributable.head<2>() += n.head<2>();
        f.max_drift_m = std::max(f.max_drift_m, d.norm());
        f.max_attributable_m = std::max(f.max_attributable_m, attributable.norm());
        f.sensor_floor_m = std::max(f.sensor_floor_m, n.head<2>().norm());
        f.max_wind_m_s = std::max(f.max_wind_m_s, flight.world().wind_m_s().norm());
      });
  f.final_drift_m = (flight.world().uav_state().position_m - start).norm();
  return f;
}

struct HoverCase {
  const char* name;
  double control_hz;
  double tick_hz;
};

class AutopilotHover : public ::testing::TestWithParam<HoverCase> {};

TEST_P(AutopilotHover, DriftBelow3cmOver30sInGustyWindWithIdealSensors) {
  const HoverCase& c = GetParam();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const HoverFigures f = hover(c.control_hz, c.tick_hz, false, seed);
    std::printf(
        "[hover ideal sensors %s seed %llu] max drift %.3f m, final %.3f m, peak wind "
        "%.2f m/s\n",
        c.name, static_cast<unsigned long long>(seed), f.max_drift_m, f.final_drift_m,
        f.max_wind_m_s);
    EXPECT_LT(f.max_drift_m, 0.03) << "seed " << seed;
  }
}

// The requirement, on every seed: under 0.1 m over 30 s with zero command. Horizontally
// the autopilot's only position source is the velocity sensor (0.02 m/s white noise at 50 Hz by
// default), so the true position random-walks by the integral of that noise, sigma =
// 0.02 m/s x sqrt(0.02 s x 30 s) = 0.016 m per axis; the rest (the "drift not explained by the
// sensor") is the autopilot's own share against the wind, asserted separately so that a worse
// controller cannot hide behind a lucky noise draw.
TEST_P(AutopilotHover, DriftBelow10cmOver30sInGustyWindWithDefaultNoise) {
  const HoverCase& c = GetParam();
  constexpr int kSeeds = 10;
  constexpr double kRequirementM = 0.1;
  constexpr double kAutopilotShareM = 0.05;
  std::vector<double> drifts;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const HoverFigures f = hover(c.control_hz, c.tick_hz, true, seed);
    std::printf(
        "[hover noisy %s seed %llu] max drift %.3f m (final %.3f m); integrated "
        "velocity-sensor error up to %.3f m; drift not explained by it %.3f m; peak "
        "wind %.2f m/s\n",
        c.name, static_cast<unsigned long long>(seed), f.max_drift_m, f.final_drift_m,
        f.sensor_floor_m, f.max_attributable_m, f.max_wind_m_s);
    EXPECT_LT(f.max_drift_m, kRequirementM) << "seed " << seed;
    EXPECT_LT(f.max_attributable_m, kAutopilotShareM) << "seed " << seed;
    drifts.push_back(f.max_drift_m);
  }
  std::sort(drifts.begin(), drifts.end());
  const double median = 0.5 * (drifts[kSeeds / 2 - 1] + drifts[kSeeds / 2]);
  std::printf("[hover noisy %s] median max drift %.3f m, max %.3f m over %d seeds\n", c.name,
              median, drifts.back(), kSeeds);
  RecordProperty("median_max_drift_m", std::to_string(median));
  RecordProperty("max_drift_m", std::to_string(drifts.back()));
}

INSTANTIATE_TEST_SUITE_P(Wind, AutopilotHover,
                         ::testing::Values(HoverCase{"250Hz", 250.0, 0.0},
                                           HoverCase{"100Hz_tick", 100.0, 100.0}),
                         [](const ::testing::TestParamInfo<HoverCase>& info) {
                           return std::string(info.param.name);
                         });

// --- position hold --------------------------------------------------------------------------

// The horizontal position reference integrates the commanded (reference-model) velocity and the
// velocity integral carries the wind, so a steady wind leaves no position offset and a velocity
// command moves the UAV by its integral. Ideal sensors: the dead-reckoned position is then the
// true one, and these figures are the controller's alone.
struct WindOffset {
  double at_5s_m = 0.0;
  double at_20s_m = 0.0;
};

/// 20 s of zero command in a steady 1.8 m/s wind, ideal sensors: the horizontal distance from
/// the held reference, in true coordinates (the true position when the autopilot starts plus the
/// integral of its reference velocity, which starts from the measured velocity).
WindOffset steady_wind_offset(const AutopilotConfig& config) {
  FlightOptions o;
  o.wind.mean_m_s = Eigen::Vector3d(1.5, -1.0, 0.0);
  Flight flight(o, config);
  bool started = false;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  double last_t = 0.0;
  WindOffset f;
  flight.run(
      20.0,
      [](double, VelocityCommand& c) {
        c.velocity_m_s.setZero();
        return true;
      },
      [&](const FlightSample& s) {
        if (!s.output->valid) {
          return;
        }
        if (!started) {
          reference = s.truth->position_m;
          started = true;
        } else {
          reference += s.output->reference_velocity_m_s * (s.t_s - last_t);
        }
        last_t = s.t_s;
        if (std::abs(s.t_s - 5.0) < 1e-9) {
          f.at_5s_m = (s.truth->position_m - reference).head<2>().norm();
        }
      });
  f.at_20s_m = (flight.world().uav_state().position_m - reference).head<2>().norm();
  return f;
}

TEST(AutopilotPositionHold, SteadyWindLeavesNoPositionOffset) {
  const WindOffset hold = steady_wind_offset(AutopilotConfig{});
  AutopilotConfig velocity_only;
  velocity_only.gains.position_p_1_s = 0.0;
  const WindOffset pi = steady_wind_offset(velocity_only);
  std::printf(
      "[steady wind 1.8 m/s] offset from the held position %.4f m at 5 s, %.4f m at 20 s "
      "(velocity PI alone: %.4f m, %.4f m)\n",
      hold.at_5s_m, hold.at_20s_m, pi.at_5s_m, pi.at_20s_m);
  EXPECT_LT(hold.at_5s_m, 0.015);
  EXPECT_LT(hold.at_20s_m, 0.002);
  // Without the position loop the integral holds the wind at an offset of
  // (drag x wind / m) / K_i = 0.29 / 8 = 0.036 m.
  EXPECT_GT(pi.at_20s_m, 0.025);
}

TEST(AutopilotPositionHold, AVelocityCommandMovesTheUavByItsIntegral) {
  FlightOptions o;
  o.wind.mean_m_s = Eigen::Vector3d(0.5, 0.5, 0.0);
  Flight flight(o);
  const Eigen::Vector3d start = flight.world().uav_state().position_m;
  flight.run(12.0, [](double t, VelocityCommand& c) {
    c.velocity_m_s.setZero();
    if (t >= 2.0 && t < 4.0) {
      c.velocity_m_s = Eigen::Vector3d(1.0, -0.5, 0.0);  // 2 m along x, -1 m along y
    }
    return true;
  });
  const Eigen::Vector3d moved = flight.world().uav_state().position_m - start;
  std::printf("[command integral (2, -1, 0) m] moved (%.4f, %.4f, %.4f) m\n", moved.x(), moved.y(),
              moved.z());
  EXPECT_NEAR(moved.x(), 2.0, 0.01);
  EXPECT_NEAR(moved.y(), -1.0, 0.01);
  EXPECT_NEAR(moved.z(), 0.0, 0.01);
}

// --- limits ------------------------------------------------------------------------------------

TEST(AutopilotLimits, TiltThrustRateAndRotorLimitsHoldUnderAggressiveCommands) {
  AutopilotConfig config;
  config.limits.max_tilt_rad = 20.0 * kPi / 180.0;
  config.limits.max_horizontal_speed_m_s = 3.0;
  config.limits.max_vertical_speed_m_s = 2.0;
  config.limits.max_reference_acceleration_m_s2 = 6.0;  // more than the 20 deg tilt allows
  config.limits.max_yaw_rate_rad_s = 2.0;
  FlightOptions o;
  o.noise = true;
  o.wind = moderate_gusty_wind();
  Flight flight(o, config);
  const double max_thrust_n =
      config.limits.max_thrust_fraction * XMixer(config.airframe).max_total_thrust_n();
  const double min_thrust_n =
      config.limits.min_thrust_fraction * XMixer(config.airframe).max_total_thrust_n();
  double max_tilt_setpoint = 0.0;
  double max_tilt = 0.0;
  double max_speed_xy = 0.0;
  bool tilt_limited = false;
  bool rate_limited = false;
  flight.run(
      12.0,
      [](double t, VelocityCommand& c) {
        // Reversals every 2 s between far-out-of-limit commands, with a fast yaw; net climb 0.
        const double sign = std::fmod(t - 1.0, 4.0) < 2.0 ? 1.0 : -1.0;
        c.velocity_m_s = sign * Eigen::Vector3d(8.0, -6.0, 4.0);
        c.yaw_rate_rad_s = sign * 5.0;
        return t > 1.0 && t <= 9.0;
      },
      [&](const FlightSample& s) {
        const AutopilotOutput& out = *s.output;
        if (!out.valid) {
          return;  // before the first velocity sample
        }
        max_tilt_setpoint = std::max(max_tilt_setpoint, out.tilt_setpoint_rad);
        max_tilt = std::max(max_tilt, testing::tilt_rad(s.truth->attitude));
        max_speed_xy = std::max(max_speed_xy, s.truth->velocity_m_s.head<2>().norm());
        tilt_limited = tilt_limited || out.tilt_limited;
        rate_limited = rate_limited || out.rate_limited;
        EXPECT_GE(out.thrust_n, min_thrust_n - 1e-9);
        EXPECT_LE(out.thrust_n, max_thrust_n + 1e-9);
        for (int a = 0; a < 3; ++a) {
          EXPECT_LE(std::abs(out.rate_setpoint_rad_s(a)), config.limits.max_rate_rad_s(a) + 1e-12);
        }
        for (double w : out.rotor_speed_rad_s) {
          EXPECT_GE(w, config.airframe.min_rotor_speed_rad_s);
          EXPECT_LE(w, config.airframe.max_rotor_speed_rad_s);
        }
        EXPECT_LE(out.velocity_target_m_s.head<2>().norm(),
                  config.limits.max_horizontal_speed_m_s + 1e-12);
        EXPECT_LE(std::abs(out.velocity_target_m_s.z()), config.limits.max_vertical_speed_m_s);
      });
  std::printf(
      "[limits] tilt setpoint max %.2f deg (limit 20), actual tilt max %.2f deg, "
      "horizontal speed max %.2f m/s (limit 3)\n",
      max_tilt_setpoint * 180.0 / kPi, max_tilt * 180.0 / kPi, max_speed_xy);
  EXPECT_TRUE(tilt_limited);
  EXPECT_TRUE(rate_limited);
  EXPECT_LE(max_tilt_setpoint, config.limits.max_tilt_rad + 1e-9);
  EXPECT_LE(max_tilt, config.limits.max_tilt_rad + 5.0 * kPi / 180.0);
  EXPECT_LE(max_speed_xy, 1.15 * config.limits.max_horizontal_speed_m_s);
  EXPECT_GT(flight.world().uav_state().position_m.z(), 0.5);  // still flying
}

// --- stale command -------------------------------------------------------------------------------

TEST(AutopilotStale, StaleCommandMakesItHover) {
  FlightOptions o;
  o.noise = true;
  Flight flight(o);
  constexpr double kLastCommand = 3.0;
  double stale_at = -1.0;
  double max_speed_late = 0.0;
  Eigen::Vector3d hover_start = Eigen::Vector3d::Zero();
  double max_hover_drift = 0.0;
  flight.run(
      12.0,
      [&](double t, VelocityCommand& c) {
        c.velocity_m_s = Eigen::Vector3d(1.0, 0.5, 0.2);
        return t <= kLastCommand;
      },
      [&](const FlightSample& s) {
        if (stale_at < 0.0 && s.output->mode == AutopilotMode::kHoverStaleCommand) {
          stale_at = s.t_s;
        }
        if (s.t_s > kLastCommand + 0.2) {
          EXPECT_EQ(s.output->mode, AutopilotMode::kHoverStaleCommand) << "t " << s.t_s;
          EXPECT_EQ(s.output->velocity_target_m_s.norm(), 0.0);
        }
        if (s.t_s > kLastCommand + 2.5) {
          max_speed_late = std::max(max_speed_late, s.truth->velocity_m_s.norm());
        }
        if (s.t_s >= kLastCommand + 2.5 && hover_start.isZero()) {
          hover_start = s.truth->position_m;
        }
        if (!hover_start.isZero()) {
          max_hover_drift = std::max(max_hover_drift, (s.truth->position_m - hover_start).norm());
        }
      });
  std::printf(
      "[stale] command stale after %.3f s; speed after 2.5 s <= %.3f m/s; drift while "
      "hovering (6.5 s) %.3f m\n",
      stale_at - kLastCommand, max_speed_late, max_hover_drift);
  EXPECT_NEAR(stale_at - kLastCommand, 0.2, 0.005);
  EXPECT_EQ(flight.autopilot().command_stale_events(), 1u);
  EXPECT_LT(max_speed_late, 0.1);
  EXPECT_LT(max_hover_drift, 0.1);
}

TEST(AutopilotStale, ShortVelocitySensorOutageIsRiddenThrough) {
  FlightOptions o;
  o.noise = true;
  o.wind = moderate_gusty_wind();
  Flight flight(o);
  bool held = false;
  const Eigen::Vector3d start = flight.world().uav_state().position_m;
  flight.run(
      10.0,
      [&](double t, VelocityCommand& c) {
        flight.drop_velocity = t > 4.0 && t < 5.0;
        c.velocity_m_s.setZero();
        return true;
      },
      [&](const FlightSample& s) {
        held = held || s.output->mode == AutopilotMode::kHoldNoVelocity;
        if (s.t_s > 6.0) {
          EXPECT_EQ(s.output->mode, AutopilotMode::kTracking);
        }
      });
  const double drift = (flight.world().uav_state().position_m - start).norm();
  std::printf("[velocity outage 1 s] drift at 10 s %.3f m\n", drift);
  EXPECT_TRUE(held);
  EXPECT_LT(drift, 0.3);
}

TEST(AutopilotYaw, TracksTheCommandedYawRate) {
  FlightOptions o;
  Flight flight(o);
  double max_error = 0.0;
  flight.run(
      6.0,
      [](double, VelocityCommand& c) {
        c.yaw_rate_rad_s = 0.5;
        return true;
      },
      [&](const FlightSample& s) {
        if (s.t_s > 2.0) {
          const double yaw_rate = (s.truth->attitude * s.truth->angular_velocity_rad_s).z();
          max_error = std::max(max_error, std::abs(yaw_rate - 0.5));
        }
      });
  EXPECT_LT(max_error, 0.05);
}

}  // namespace
}  // namespace coop::uav
