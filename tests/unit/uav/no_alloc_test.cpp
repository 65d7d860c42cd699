// Autopilot::step() and the input setters perform no heap allocation. The global operator new
// is replaced in this binary to count allocations.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <vector>

#include "autopilot.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

[[gnu::noinline]] void* acquire(std::size_t size) { return std::malloc(size == 0 ? 1 : size); }
[[gnu::noinline]] void release(void* p) noexcept { std::free(p); }
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = acquire(size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }

namespace coop::uav {
namespace {

long allocations_during(const std::function<void()>& body) {
  g_allocations = 0;
  g_counting = true;
  body();
  g_counting = false;
  return g_allocations.load();
}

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
