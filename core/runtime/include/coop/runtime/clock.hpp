/// @file
/// Wall-clock stamps used in message headers.
#pragma once

#include <chrono>
#include <cstdint>

namespace coop::runtime {

/// CLOCK_REALTIME in nanoseconds since the epoch: comparable across processes on one host.
inline std::int64_t wall_time_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace coop::runtime
