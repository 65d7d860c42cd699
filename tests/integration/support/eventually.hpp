/// @file
/// Waiting for a condition in tests that talk to other processes or DDS.
#pragma once

#include <chrono>
#include <thread>

namespace coop::testing {

/// Polls `pred` every `poll` until it holds or `timeout` has passed; then one last look.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = std::chrono::seconds(5),
                std::chrono::milliseconds poll = std::chrono::milliseconds(5)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) {
      return true;
    }
    std::this_thread::sleep_for(poll);
  }
  return pred();
}

}  // namespace coop::testing
