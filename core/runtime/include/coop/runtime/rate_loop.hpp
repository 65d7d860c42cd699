/// @file
/// Fixed-rate loop on the steady clock with overrun counting.
#pragma once

#include <chrono>
#include <cstdint>

#include "coop/runtime/stop.hpp"

namespace coop::runtime {

/// Paces iterations at a fixed period. An iteration that ends after the next tick's deadline is
/// an overrun: it is counted and the schedule restarts from now (no burst of catch-up ticks),
/// unless the loop may catch up: then ticks that are late by at most `max_catch_up_s` run at once
/// and keep the schedule (a simulator descheduled for a few ticks on a loaded machine still runs
/// at real time), and only a longer lag restarts it (and is counted).
class RateLoop {
 public:
  using Clock = std::chrono::steady_clock;

  /// @param rate_hz iterations per second, > 0 and finite (std::invalid_argument otherwise).
  /// @param max_catch_up_s lag behind the schedule that is caught up, s (>= 0, finite; 0: none).
  explicit RateLoop(double rate_hz, double max_catch_up_s = 0.0);

  /// Sleeps until the next tick. Returns false when `stop` was requested (immediately, even in
  /// the middle of the sleep).
  bool wait_next(StopFlag& stop);

  /// Leaves out the next `ticks` ticks of the schedule: the next wait_next() sleeps until the
  /// tick after them, on the same schedule. For a loop whose work another thread already does at
  /// its rate (a UGV agent steps on its encoder samples): idle ticks cost a wake-up each.
  void skip(std::uint64_t ticks);

  double period_s() const { return std::chrono::duration<double>(period_).count(); }
  std::uint64_t iterations() const { return iterations_; }
  std::uint64_t overruns() const { return overruns_; }
  /// Ticks that ran late, without sleeping, to catch up with the schedule.
  std::uint64_t caught_up() const { return caught_up_; }
  /// Ticks left out by skip().
  std::uint64_t skipped() const { return skipped_; }
  /// Ticks of the schedule per second since the first one: iterations and skipped ticks.
  double measured_rate_hz() const;

 private:
  Clock::duration period_;
  Clock::duration max_catch_up_{};
  Clock::time_point start_{};
  Clock::time_point next_{};
  std::uint64_t iterations_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t caught_up_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace coop::runtime
