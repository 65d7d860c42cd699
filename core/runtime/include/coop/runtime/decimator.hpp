/// @file
/// Publishing a periodic output at a lower rate than the loop that computes it.
#pragma once

#include <cmath>
#include <stdexcept>

namespace coop::runtime {

/// due(now) is true at the first call, then at the first call at or after each further period
/// (on the caller's clock: sim time in lockstep, so the choice is deterministic). After a gap
/// longer than a period it restarts from the call that ends the gap instead of firing to catch
/// up. A rate of 0 (or one at least the caller's own) makes every call due.
class Decimator {
 public:
  /// @param rate_hz outputs per second, >= 0 (0: every call); throws std::invalid_argument else.
  explicit Decimator(double rate_hz) {
    if (!std::isfinite(rate_hz) || rate_hz < 0.0) {
      throw std::invalid_argument("rate must be a finite number >= 0 Hz (0: every step)");
    }
    period_s_ = rate_hz > 0.0 ? 1.0 / rate_hz : 0.0;
  }

  bool due(double now_s) {
    if (period_s_ == 0.0) {
      return true;
    }
    // Half a microsecond of slack: loop times are sums of tick periods in floating point.
    if (started_ && now_s + 5e-7 < next_s_) {
      return false;
    }
    next_s_ = started_ && now_s < next_s_ + period_s_ ? next_s_ + period_s_ : now_s + period_s_;
    started_ = true;
    return true;
  }

 private:
  double period_s_ = 0.0;
  bool started_ = false;
  double next_s_ = 0.0;
};

}  // namespace coop::runtime
