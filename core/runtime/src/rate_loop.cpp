#include "coop/runtime/rate_loop.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace coop::runtime {

RateLoop::RateLoop(double rate_hz, double max_catch_up_s) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0 || rate_hz > 1e6) {
    throw std::invalid_argument("rate_hz must be in (0, 1e6], got " + std::to_string(rate_hz));
  }
  if (!std::isfinite(max_catch_up_s) || max_catch_up_s < 0.0 || max_catch_up_s > 60.0) {
    throw std::invalid_argument("max_catch_up_s must be in [0, 60], got " +
                                std::to_string(max_catch_up_s));
  }
  period_ =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  max_catch_up_ =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(max_catch_up_s));
}

bool RateLoop::wait_next(StopFlag& stop) {
  const auto now = Clock::now();
  if (iterations_ == 0) {
    start_ = now;
    next_ = now;
  } else {
    next_ += period_;
    if (now > next_) {
      if (now - next_ <= max_catch_up_) {
        ++caught_up_;  // runs at once: wait_until(next_) does not sleep
      } else {
        ++overruns_;
        next_ = now;
      }
    }
  }
  if (stop.wait_until(next_)) {
    return false;
  }
  ++iterations_;
  return true;
}

void RateLoop::skip(std::uint64_t ticks) {
  next_ += period_ * static_cast<Clock::rep>(ticks);
  skipped_ += ticks;
}

double RateLoop::measured_rate_hz() const {
  const std::uint64_t ticks = iterations_ + skipped_;
  if (iterations_ < 1 || ticks < 2) {
    return 0.0;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  return elapsed > 0.0 ? static_cast<double>(ticks - 1) / elapsed : 0.0;
}

}  // namespace coop::runtime
