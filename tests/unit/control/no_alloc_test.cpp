// control_step() performs no heap allocation for N up to the workspace capacity. The global
// operator new is replaced in this binary to count allocations; the structured path uses only
// std::vector of fixed-size Eigen types, so every allocation it could make goes through it.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#include "coop/control/controller.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

using coop::testing::allocations_during;

TEST(ControlNoAlloc, CounterSeesAllocations) {
  EXPECT_GT(allocations_during([] { std::vector<int> v(10); }), 0);
}

TEST(ControlNoAlloc, StepDoesNotAllocateWithinCapacity) {
  test::Random random(91);
  for (const Scheme scheme : {Scheme::kScheme1, Scheme::kScheme2, Scheme::kScheme2Adaptive}) {
    ControllerParams params;
    params.mission.scheme = scheme;
    params.mission.v_nav_m_s = Eigen::Vector2d(0.1, 0.0);
    params.mission.k_oa_s_m = 100.0;
    params.capacity = 64;
    const ControllerConfig config(params);
    ControlWorkspace workspace(config);
    StepOutput output(params.capacity);
    std::vector<StepInput> inputs;
    for (const int n : {64, 5, 33, 64, 2}) {
      StepInput input = test::make_input(test::random_scene(random, n, n % 2 == 1, false));
      input.omega_A_body_rad_s = Eigen::Vector3d(0.1, 0.0, -0.1);
      input.v_oa_m_s.assign(static_cast<std::size_t>(n), Eigen::Vector2d(0.01, 0.0));
      inputs.push_back(input);
    }
    inputs.push_back(StepInput{});     // N = 0
    inputs.push_back(inputs.front());  // behind the camera
    inputs.back().r_world_m[7].z() = 1.0;
    const long count = allocations_during([&] {
      for (int repeat = 0; repeat < 3; ++repeat) {
        for (const StepInput& input : inputs) control_step(config, input, workspace, output);
      }
    });
    EXPECT_EQ(count, 0) << to_string(scheme);
    EXPECT_EQ(output.status, Status::kBehindCamera);
  }
}

TEST(ControlNoAlloc, StepBeyondCapacityGrowsOnce) {
  test::Random random(92);
  ControllerParams params;
  params.capacity = 4;
  const ControllerConfig config(params);
  ControlWorkspace workspace(config);
  StepOutput output(4);
  const StepInput input = test::make_input(test::random_scene(random, 12, false, false));
  EXPECT_GT(allocations_during([&] { control_step(config, input, workspace, output); }), 0);
  EXPECT_TRUE(output.diagnostics.capacity_exceeded);
  EXPECT_EQ(allocations_during([&] { control_step(config, input, workspace, output); }), 0);
}

}  // namespace
}  // namespace coop::control
