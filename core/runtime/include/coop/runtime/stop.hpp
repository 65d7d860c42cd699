/// @file
/// Cooperative shutdown: a stop flag that loops wait on, and SIGINT/SIGTERM routed to it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace coop::runtime {

/// A stop request that any thread can raise and any thread can wait on.
class StopFlag {
 public:
  void request();
  bool requested() const { return requested_.load(std::memory_order_acquire); }
  /// Sleeps until `deadline` or a stop request. Returns true if stop was requested.
  bool wait_until(std::chrono::steady_clock::time_point deadline);
  /// Sleeps until a stop request.
  void wait();

 private:
  std::atomic<bool> requested_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
};

/// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread it creates later,
/// Fast DDS's included) and waits for them on a dedicated thread, which raises `flag`.
/// Construct it in main() before any other thread exists.
class SignalStopper {
 public:
  explicit SignalStopper(StopFlag& flag);
  ~SignalStopper();
  SignalStopper(const SignalStopper&) = delete;
  SignalStopper& operator=(const SignalStopper&) = delete;

  /// The signal that raised the flag, or 0.
  int received_signal() const { return signal_.load(); }

 private:
  StopFlag& flag_;
  std::atomic<int> signal_{0};
  std::thread thread_;
};

/// Asks the kernel to send SIGTERM to this process when its parent exits (PR_SET_PDEATHSIG), so
/// children of a killed supervisor do not linger. Returns false if the parent is already gone.
bool exit_with_parent();

}  // namespace coop::runtime
