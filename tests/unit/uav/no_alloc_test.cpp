// Autopilot::step() and the input setters perform no heap allocation. The global operator new
// is replaced in this binary to count allocations.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <vector>

#include "autopilot.hpp"

namespace coop::uav {
namespace {

using coop::testing::allocations_during;

TEST(AutopilotNoAlloc, CounterSeesAllocations) {
  EXPECT_GT(allocations_during([] { std::vector<int> v(10); }), 0);
}

TEST(AutopilotNoAlloc, StepAndInputsDoNotAllocate) {
  Autopilot ap{AutopilotConfig{}};
  const long n = allocations_during([&] {
    for (int k = 1; k <= 2000; ++k) {
      const double t = 0.004 * k;
      ImuSample imu;
      imu.stamp_s = t;
      imu.attitude =
          Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * std::sin(t), Eigen::Vector3d::UnitY()));
      ap.set_imu(imu);
      if (k % 5 == 0 && (k < 800 || k > 1200)) {  // includes a velocity-sensor outage
        ap.set_velocity({t, Eigen::Vector3d(0.1, 0.0, 0.0)});
        ap.set_altimeter({t, 1.5});
      }
      VelocityCommand c;
      c.stamp_s = t;
      c.velocity_m_s = Eigen::Vector3d(5.0, -1.0, 2.0);
      if (k < 1500) {  // then stale: hover
        ap.set_command(c);
      }
      ap.step(t);
    }
  });
  EXPECT_EQ(n, 0);
}

}  // namespace
}  // namespace coop::uav
