// One full control step (control.md section 9) for N = 4 ... 1024: the O(N) structured step on a
// tilted UAV (general Jacobians), the same on a level UAV (section 4 fast path), and the dense
// COD reference (O(N^3), shown up to N = 256 only; N = 1024 takes seconds per step).
#include <benchmark/benchmark.h>

#include <random>

#include <Eigen/Geometry>

#include "coop/control/controller.hpp"
#include "coop/control/dense_reference.hpp"

namespace coop::control {
namespace {

ControllerParams bench_params(std::size_t capacity) {
  ControllerParams params;
  params.mission.scheme = Scheme::kScheme2Adaptive;
  params.mission.formation_enabled = true;
  params.mission.v_nav_m_s = Eigen::Vector2d(0.1, 0.0);
  params.mission.k_oa_s_m = 200.0;
  params.capacity = capacity;
  return params;
}

/// N UGVs spread under a UAV 2 m up (tilted by 0.1 rad when `tilted`), avoidance on 1 in 8.
StepInput bench_input(int n, bool tilted) {
  std::mt19937_64 engine(1234);
  std::uniform_real_distribution<> spread(-0.8, 0.8);
  StepInput input;
  input.reserve(static_cast<std::size_t>(n));
  input.R_A = tilted
                  ? Eigen::Matrix3d(Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 1, 0).normalized()))
                  : Eigen::Matrix3d(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  input.omega_A_body_rad_s = Eigen::Vector3d(0.05, -0.02, 0.1);
  for (int i = 0; i < n; ++i) {
    input.ugv_ids.push_back(static_cast<std::uint32_t>(i));
    input.r_world_m.emplace_back(spread(engine), spread(engine), -2.0);
    input.v_oa_m_s.push_back(i % 8 == 0 ? Eigen::Vector2d(0.05, -0.02) : Eigen::Vector2d::Zero());
  }
  return input;
}

void run_structured(benchmark::State& state, bool tilted) {
  const int n = static_cast<int>(state.range(0));
  const ControllerConfig config(bench_params(static_cast<std::size_t>(n)));
  ControlWorkspace workspace(config);
  StepOutput output(static_cast<std::size_t>(n));
  const StepInput input = bench_input(n, tilted);
  for (auto _ : state) {
    control_step(config, input, workspace, output);
    benchmark::DoNotOptimize(output.v_A_m_s.data());
    benchmark::ClobberMemory();
  }
  if (output.status != Status::kOk || output.diagnostics.hover_fast_path == tilted) {
    state.SkipWithError("unexpected status or path");
  }
  state.SetComplexityN(n);
}

void BM_StructuredStep(benchmark::State& state) { run_structured(state, true); }
void BM_StructuredStepHover(benchmark::State& state) { run_structured(state, false); }

void BM_DenseStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const ControllerConfig config(bench_params(static_cast<std::size_t>(n)));
  const StepInput input = bench_input(n, true);
  for (auto _ : state) {
    StepOutput output = dense_control_step(config, input);
    benchmark::DoNotOptimize(output.v_A_m_s.data());
  }
  state.SetComplexityN(n);
}

BENCHMARK(BM_StructuredStep)->RangeMultiplier(4)->Range(4, 1024)->Complexity(benchmark::oN);
BENCHMARK(BM_StructuredStepHover)->RangeMultiplier(4)->Range(4, 1024)->Complexity(benchmark::oN);
BENCHMARK(BM_DenseStep)->RangeMultiplier(4)->Range(4, 256)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace coop::control

BENCHMARK_MAIN();
