// Quadrotor model: trim, equilibrium, free fall, ground contact, rotor layout, motor lag and
// the RK4 integration error.
#include "coop/sim/quadrotor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "coop/sim/wind.hpp"

namespace coop::sim {
namespace {

constexpr double kG = 9.81;
constexpr double kDt = 1e-3;

QuadrotorState airborne_at_hover(const QuadrotorModel& model, double z_m) {
  QuadrotorState state;
  state.position_m = Eigen::Vector3d(0.0, 0.0, z_m);
  state.rotor_speed_rad_s.fill(model.hover_speed_rad_s());
  return state;
}

RotorSpeeds all(double speed) {
  RotorSpeeds speeds;
  speeds.fill(speed);
  return speeds;
}

TEST(Quadrotor, HoverSpeedCarriesTheWeight) {
  const QuadrotorParams params;
  const double w = hover_rotor_speed_rad_s(params, kG);
  EXPECT_NEAR(4.0 * params.thrust_coefficient_n_s2 * w * w, params.mass_kg * kG, 1e-12);
  EXPECT_NEAR(w, 495.6, 0.1);  // Pelican defaults
}

TEST(Quadrotor, HoverEquilibriumHoldsWithTrimSpeed) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  QuadrotorState state = airborne_at_hover(model, 2.0);
  const RotorSpeeds trim = all(model.hover_speed_rad_s());
  for (int k = 0; k < 10000; ++k) {  // 10 s
    model.step(state, trim, Eigen::Vector3d::Zero(), kDt);
  }
  const double drift_m = (state.position_m - Eigen::Vector3d(0.0, 0.0, 2.0)).norm();
  std::printf("[ integrator ] hover at trim speed, 10 s at 1 kHz: drift %.3e m\n", drift_m);
  EXPECT_LT(drift_m, 1e-9);
  EXPECT_LT(state.velocity_m_s.norm(), 1e-9);
  EXPECT_LT(state.angular_velocity_rad_s.norm(), 1e-12);
  EXPECT_LT(state.attitude.angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
}

TEST(Quadrotor, FreeFallMatchesGravity) {
  QuadrotorParams params;
  params.linear_drag_n_s_m.setZero();
  const QuadrotorModel model(params, kG);
  QuadrotorState state;
  const double z0 = 100.0;
  state.position_m.z() = z0;
  double worst_m = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    model.step(state, all(0.0), Eigen::Vector3d::Zero(), kDt);
    const double t = k * kDt;
    worst_m = std::max(worst_m, std::abs(state.position_m.z() - (z0 - 0.5 * kG * t * t)));
    ASSERT_NEAR(state.velocity_m_s.z(), -kG * t, 1e-9);
  }
  std::printf("[ integrator ] free fall, 3 s at 1 kHz: max |z - (z0 - g t^2 / 2)| = %.3e m\n",
              worst_m);
  EXPECT_LT(worst_m, 1e-9);
  EXPECT_EQ(state.position_m.x(), 0.0);
}

TEST(Quadrotor, RestsOnTheGroundWithoutFallingThrough) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  QuadrotorState state;
  state.position_m = Eigen::Vector3d(0.3, -0.2, 1.0);
  state.attitude = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ());
  for (int k = 0; k < 3000; ++k) {
    model.step(state, all(0.0), Eigen::Vector3d::Zero(), kDt);
    ASSERT_GE(state.position_m.z(), 0.0);
  }
  EXPECT_TRUE(state.on_ground);
  EXPECT_EQ(state.position_m.z(), 0.0);
  EXPECT_EQ(state.velocity_m_s.norm(), 0.0);
  // Held level on its landing gear.
  EXPECT_NEAR((state.attitude * Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-12);
}

TEST(Quadrotor, LiftsOffWhenThrustExceedsWeight) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  QuadrotorState state;
  state.on_ground = true;
  for (int k = 0; k < 1000; ++k) {
    model.step(state, all(1.1 * model.hover_speed_rad_s()), Eigen::Vector3d::Zero(), kDt);
  }
  EXPECT_FALSE(state.on_ground);
  EXPECT_GT(state.position_m.z(), 0.5);
}

TEST(Quadrotor, RotorOrderAndSpinMatchTheIdl) {
  const QuadrotorParams params;
  // 0 front-right, 1 rear-left, 2 front-left, 3 rear-right (FLU: x forward, y left).
  EXPECT_GT(rotor_position_body_m(params, 0).x(), 0.0);
  EXPECT_LT(rotor_position_body_m(params, 0).y(), 0.0);
  EXPECT_LT(rotor_position_body_m(params, 1).x(), 0.0);
  EXPECT_GT(rotor_position_body_m(params, 1).y(), 0.0);
  EXPECT_GT(rotor_position_body_m(params, 2).x(), 0.0);
  EXPECT_GT(rotor_position_body_m(params, 2).y(), 0.0);
  EXPECT_LT(rotor_position_body_m(params, 3).x(), 0.0);
  EXPECT_LT(rotor_position_body_m(params, 3).y(), 0.0);
  EXPECT_NEAR(rotor_position_body_m(params, 0).norm(), params.arm_length_m, 1e-15);

  const double w = hover_rotor_speed_rad_s(params, kG);
  const double fast = 1.05 * w;
  // Faster CCW rotors (FR, RL): reaction torque yaws the body clockwise (negative z).
  EXPECT_LT(rotor_wrench(params, {fast, fast, w, w}).torque_n_m.z(), 0.0);
  // Faster left rotors (RL, FL): positive roll about x.
  EXPECT_GT(rotor_wrench(params, {w, fast, fast, w}).torque_n_m.x(), 0.0);
  // Faster front rotors (FR, FL): nose up, negative pitch about y.
  EXPECT_LT(rotor_wrench(params, {fast, w, fast, w}).torque_n_m.y(), 0.0);
  // Equal speeds: no torque at all.
  EXPECT_EQ(rotor_wrench(params, all(w)).torque_n_m.norm(), 0.0);
}

TEST(Quadrotor, MixerInvertsTheRotorWrench) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  const RotorSpeeds speeds{510.0, 480.0, 500.0, 495.0};
  const RotorWrench wrench = rotor_wrench(model.params(), speeds);
  const RotorSpeeds mixed = model.mix(wrench.thrust_n, wrench.torque_n_m);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(mixed[i], speeds[i], 1e-9);
  }
}

TEST(Quadrotor, MotorsFollowTheirFirstOrderLag) {
  const QuadrotorParams params;
  const QuadrotorModel model(params, kG);
  QuadrotorState state = airborne_at_hover(model, 50.0);
  const double w0 = model.hover_speed_rad_s();
  const RotorSpeeds command{600.0, 600.0, 400.0, 400.0};
  for (int k = 0; k < 40; ++k) {
    model.step(state, command, Eigen::Vector3d::Zero(), kDt);
  }
  const double t = 40 * kDt;
  EXPECT_NEAR(state.rotor_speed_rad_s[0],
              600.0 + (w0 - 600.0) * std::exp(-t / params.motor_time_constant_up_s), 1e-9);
  EXPECT_NEAR(state.rotor_speed_rad_s[2],
              400.0 + (w0 - 400.0) * std::exp(-t / params.motor_time_constant_down_s), 1e-9);
}

TEST(Quadrotor, CommandsAreClampedToTheMotorRange) {
  const QuadrotorParams params;
  const QuadrotorModel model(params, kG);
  QuadrotorState state = airborne_at_hover(model, 50.0);
  for (int k = 0; k < 1000; ++k) {
    model.step(state, {5000.0, -100.0, 5000.0, -100.0}, Eigen::Vector3d::Zero(), kDt);
  }
  EXPECT_LE(state.rotor_speed_rad_s[0], params.max_rotor_speed_rad_s);
  EXPECT_NEAR(state.rotor_speed_rad_s[0], params.max_rotor_speed_rad_s, 1e-6);
  EXPECT_GE(state.rotor_speed_rad_s[1], 0.0);
  EXPECT_NEAR(state.rotor_speed_rad_s[1], 0.0, 1e-6);
}

// RK4 error on a closed-form trajectory: vertical climb from hover after a step in the rotor
// command, through the exact motor response (no drag). z(t) integrates
// (4 k_f / m) (c + (w0 - c) e^{-t/tau})^2 - g twice.
TEST(QuadrotorIntegrator, VerticalClimbErrorAgainstClosedForm) {
  QuadrotorParams params;
  params.linear_drag_n_s_m.setZero();
  const QuadrotorModel model(params, kG);
  QuadrotorState state = airborne_at_hover(model, 1.0);
  const double w0 = model.hover_speed_rad_s();
  const double c = 1.2 * w0;
  const double tau = params.motor_time_constant_up_s;
  const double k = 4.0 * params.thrust_coefficient_n_s2 / params.mass_kg;
  const double a = c;
  const double b = w0 - c;
  double worst_m = 0.0;
  for (int step = 1; step <= 2000; ++step) {
    model.step(state, all(c), Eigen::Vector3d::Zero(), kDt);
    const double t = step * kDt;
    const double z =
        1.0 +
        k * (a * a * t * t / 2.0 + 2.0 * a * b * tau * (t - tau * (1.0 - std::exp(-t / tau))) +
             b * b * tau / 2.0 * (t - tau / 2.0 * (1.0 - std::exp(-2.0 * t / tau)))) -
        kG * t * t / 2.0;
    worst_m = std::max(worst_m, std::abs(state.position_m.z() - z));
  }
  std::printf("[ integrator ] vertical climb, 2 s at 1 kHz: max |z - z_exact| = %.3e m\n", worst_m);
  EXPECT_LT(worst_m, 1e-9);
}

// A 3-D manoeuvre (rotor commands changing every 10 ms, drag and gyroscopic coupling on) run at
// 1 ms, 0.5 ms and a 1/16 ms reference: the error is tiny and falls as dt^4.
TEST(QuadrotorIntegrator, ManoeuvreErrorIsFourthOrder) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  const double w0 = model.hover_speed_rad_s();
  const auto command_at = [w0](int interval) {
    const double t = 0.01 * interval;
    return RotorSpeeds{
        w0 * (1.0 + 0.02 * std::sin(3.0 * t)), w0 * (1.0 + 0.02 * std::sin(2.0 * t + 1.0)),
        w0 * (1.0 + 0.02 * std::cos(2.5 * t)), w0 * (1.0 + 0.015 * std::sin(4.0 * t + 2.0))};
  };
  const Eigen::Vector3d wind(1.0, -0.5, 0.0);
  const auto run = [&](int steps_per_interval) {
    QuadrotorState state = airborne_at_hover(model, 100.0);  // far above the ground
    const double dt = 0.01 / steps_per_interval;
    for (int interval = 0; interval < 300; ++interval) {  // 3 s
      const RotorSpeeds command = command_at(interval);
      for (int s = 0; s < steps_per_interval; ++s) {
        model.step(state, command, wind, dt);
      }
    }
    return state;
  };
  const QuadrotorState reference = run(160);
  const QuadrotorState coarse = run(10);
  const QuadrotorState fine = run(20);
  const double error_coarse = (coarse.position_m - reference.position_m).norm();
  const double error_fine = (fine.position_m - reference.position_m).norm();
  const double attitude_error = coarse.attitude.angularDistance(reference.attitude);
  std::printf(
      "[ integrator ] 3 s manoeuvre (travel %.2f m): position error %.3e m at 1 ms, %.3e m at "
      "0.5 ms (ratio %.1f), attitude error %.3e rad at 1 ms\n",
      (reference.position_m - Eigen::Vector3d(0, 0, 100)).norm(), error_coarse, error_fine,
      error_coarse / error_fine, attitude_error);
  EXPECT_LT(error_coarse, 1e-8);
  EXPECT_GT(error_coarse / error_fine, 10.0);
  EXPECT_LT(error_coarse / error_fine, 24.0);
}

TEST(Quadrotor, WindPushesAHoveringUavDownwind) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  QuadrotorState state = airborne_at_hover(model, 2.0);
  for (int k = 0; k < 1000; ++k) {
    model.step(state, all(model.hover_speed_rad_s()), Eigen::Vector3d(2.0, 0.0, 0.0), kDt);
  }
  EXPECT_GT(state.velocity_m_s.x(), 0.1);
  EXPECT_NEAR(state.velocity_m_s.y(), 0.0, 1e-12);
}

TEST(Quadrotor, StabilizerHoldsAHoverFromATiltedStart) {
  const QuadrotorModel model(QuadrotorParams{}, kG);
  QuadrotorState state = airborne_at_hover(model, 3.0);
  state.attitude = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 1.0, 0.0).normalized());
  state.velocity_m_s = Eigen::Vector3d(0.5, -0.3, 0.2);
  for (int k = 0; k < 5000; ++k) {
    model.step(state, model.stabilize(state, Eigen::Vector3d::Zero()), Eigen::Vector3d::Zero(),
               kDt);
  }
  EXPECT_LT(state.velocity_m_s.norm(), 1e-3);
  EXPECT_LT(state.angular_velocity_rad_s.norm(), 1e-3);
  EXPECT_GT(state.position_m.z(), 2.5);
}

TEST(Wind, DefaultConfigIsCalm) {
  WindModel wind(WindConfig{}, 7);
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(wind.advance(kDt).norm(), 0.0);
  }
}

TEST(Wind, GustsAreReproducibleForASeedAndDifferAcrossSeeds) {
  WindConfig config;
  config.mean_m_s = Eigen::Vector3d(1.0, 0.0, 0.0);
  config.turbulence_sigma_m_s = 0.3;
  config.gust_rate_hz = 0.5;
  config.gust_peak_m_s = 2.0;
  WindModel a(config, 11);
  WindModel b(config, 11);
  WindModel c(config, 12);
  bool differs = false;
  double peak_m_s = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d va = a.advance(kDt);
    ASSERT_EQ(va, b.advance(kDt));
    differs = differs || va != c.advance(kDt);
    peak_m_s = std::max(peak_m_s, va.norm());
  }
  EXPECT_TRUE(differs);
  EXPECT_GT(peak_m_s, 2.0);  // a gust happened on top of the mean
}

}  // namespace
}  // namespace coop::sim
