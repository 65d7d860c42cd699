// Physics + sensors of 1 UAV + N UGVs at 1 kHz: CPU time per simulated second (one iteration =
// 1000 steps = 1 simulated second). Target: N = 100 below 100 ms, i.e. 10 % of one core.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "coop/sim/world.hpp"

namespace {

using coop::sim::RotorCommand;
using coop::sim::UgvConfig;
using coop::sim::World;
using coop::sim::WorldConfig;

// Default (realistic) sensors and rates, breezy wind, N UGVs on a 0.5 m grid with a cylinder in
// every fourth cell, the UAV hovering 3 m above the middle.
WorldConfig bench_config(int n, bool sensors) {
  WorldConfig config;
  config.wind.mean_m_s = Eigen::Vector3d(1.0, 0.0, 0.0);
  config.wind.turbulence_sigma_m_s = 0.3;
  config.wind.gust_rate_hz = 0.1;
  config.wind.gust_peak_m_s = 2.0;
  config.uav.position_m = Eigen::Vector3d(0.0, 0.0, 3.0);
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const double spacing_m = 0.5;
  const double offset_m = 0.5 * spacing_m * (columns - 1);
  for (int i = 0; i < n; ++i) {
    UgvConfig ugv;
    ugv.id = static_cast<std::uint32_t>(i + 1);
    ugv.position_m =
        Eigen::Vector2d(spacing_m * (i % columns) - offset_m, spacing_m * (i / columns) - offset_m);
    ugv.heading_rad = 0.37 * i;
    config.ugvs.push_back(ugv);
  }
  for (int i = 0; i + 1 < columns; i += 2) {
    for (int j = 0; j + 1 < columns; j += 2) {
      config.obstacles.push_back(
          {Eigen::Vector2d(spacing_m * (i + 0.5) - offset_m, spacing_m * (j + 0.5) - offset_m),
           0.08});
    }
  }
  if (!sensors) {
    config.sensors.imu.enabled = false;
    config.sensors.altimeter.enabled = false;
    config.sensors.velocity.enabled = false;
    config.sensors.camera.enabled = false;
    config.sensors.encoders.enabled = false;
    config.sensors.laser.enabled = false;
    config.sensors.ground_truth.enabled = false;
  }
  return config;
}

// Commands as the process would feed them: rotor speeds and every wheel pair at 100 Hz.
void feed_commands(World& world) {
  RotorCommand rotor;
  rotor.stamp_s = world.sim_time_s();
  rotor.rotor_speed_rad_s = world.uav_model().stabilize(world.uav_state(), Eigen::Vector3d::Zero());
  world.set_rotor_command(rotor);
  for (const UgvConfig& ugv : world.config().ugvs) {
    world.set_wheel_command({ugv.id, world.sim_time_s(), 8.0 + ugv.id % 5, 10.0 - ugv.id % 3});
  }
}

void BM_WorldSimulatedSecond(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world(bench_config(n, state.range(1) != 0));
  for (int k = 0; k < 100; ++k) {
    feed_commands(world);
    world.step();
  }
  for (auto _ : state) {
    for (int k = 0; k < 1000; ++k) {
      if (k % 10 == 0) {
        feed_commands(world);
      }
      benchmark::DoNotOptimize(world.step());
    }
  }
  state.counters["ugvs"] = n;
  state.counters["contacts"] = static_cast<double>(world.stats().contacts);
  state.SetLabel(state.range(1) != 0 ? "physics+sensors" : "physics only");
}

BENCHMARK(BM_WorldSimulatedSecond)
    ->ArgNames({"N", "sensors"})
    ->Args({4, 1})
    ->Args({16, 1})
    ->Args({100, 1})
    ->Args({100, 0})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
