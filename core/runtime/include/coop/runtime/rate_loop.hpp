/// @file
/// Fixed-rate loop on the steady clock with overrun counting.
#pragma once

#include <chrono>
#include <cstdint>

#include "coop/runtime/stop.hpp"

namespace coop::runtime {

/// Paces iterations at a fixed period. An iteration that ends after the next tick's deadline is
/// an overrun: it is counted and the schedule restarts from now (no burst of catch-up ticks).
class RateLoop {
 public:
  using Clock = std::chrono::steady_clock;

  /// @param rate_hz iterations per second, > 0 and finite (std::invalid_argument otherwise).
  explicit RateLoop(double rate_hz);

  /// Sleeps until the next tick. Returns false when `stop` was requested (immediately, even in
  /// the middle of the sleep).
  bool wait_next(StopFlag& stop);

  double period_s() const { return std::chrono::duration<double>(period_).count(); }
  std::uint64_t iterations() const { return iterations_; }
  std::uint64_t overruns() const { return overruns_; }
  /// Iterations per second measured since the first tick.
  double measured_rate_hz() const;

 private:
  Clock::duration period_;
  Clock::time_point start_{};
  Clock::time_point next_{};
  std::uint64_t iterations_ = 0;
  std::uint64_t overruns_ = 0;
};

}  // namespace coop::runtime
