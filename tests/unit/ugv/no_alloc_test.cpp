// Driver::step() and the input setters perform no heap allocation. The global operator new is
// replaced in this binary to count allocations.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <vector>

#include "driver.hpp"

namespace coop::ugv {
namespace {

using coop::testing::allocations_during;

TEST(DriverNoAlloc, CounterSeesAllocations) {
  EXPECT_GT(allocations_during([] { std::vector<int> v(10); }), 0);
}

TEST(DriverNoAlloc, StepAndInputsDoNotAllocate) {
  for (const char* policy : {"radial", "radial_tangential"}) {
    DriverConfig config;
    config.robot_id = 1;
    config.oa_policy = policy;
    Driver d(config);
    std::vector<float> ranges(241, 5.0F);
    ranges[120] = 0.15F;  // an obstacle ahead
    const long n = allocations_during([&] {
      for (int k = 1; k <= 1000; ++k) {
        const double t = 0.01 * k;
        d.set_encoders({t, 1, 0.05 * k, 0.06 * k, 5.0, 6.0});
        if (k % 10 == 0) {
          ScanView s;
          s.stamp_s = t;
          s.robot_id = 1;
          s.angle_min_rad = -2.0;
          s.angle_increment_rad = 4.0 / 240.0;
          s.range_min_m = 0.02;
          s.range_max_m = 4.0;
          s.ranges_m = ranges.data();
          s.count = ranges.size();
          d.set_scan(s);
        }
        VelocityCommand c;
        c.stamp_s = t;
        c.robot_id = k % 2 == 0 ? 1 : 2;
        c.velocity_m_s = Eigen::Vector2d(0.2, 0.05);
        d.set_command(c);
        d.step(t);
      }
    });
    EXPECT_EQ(n, 0) << policy;
    EXPECT_TRUE(d.output().oa.active) << policy;
  }
}

}  // namespace
}  // namespace coop::ugv
