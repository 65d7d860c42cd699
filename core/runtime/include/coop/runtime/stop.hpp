/// @file
/// Cooperative shutdown: a stop flag that loops wait on, and SIGINT/SIGTERM routed to it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>  // kept for includers that rely on it
#include <cstdint>
#include <mutex>
#include <thread>

namespace coop::runtime {

/// A stop request that any thread - or a signal handler - can raise and any thread can wait on.
/// It is one futex word: request() is an atomic store and a FUTEX_WAKE, both async-signal-safe.
class StopFlag {
 public:
  /// Raises the flag and wakes every waiter. Async-signal-safe.
  void request();
  bool requested() const { return word_.load(std::memory_order_acquire) != 0; }
  /// Sleeps until `deadline` or a stop request. Returns true if stop was requested.
  bool wait_until(std::chrono::steady_clock::time_point deadline);
  /// Sleeps until a stop request.
  void wait();

 private:
  std::atomic<std::uint32_t> word_{0};
};

/// Routes SIGINT and SIGTERM to a StopFlag. Construct it in main() before any other thread
/// exists: it blocks both signals in the calling thread, so every thread created later (Fast
/// DDS's included) inherits the block.
///  - kThread: a dedicated thread waits for them (sigwait) and raises the flag.
///  - kHandler: no thread. Once the process's other threads exist, arm_here() installs an
///    async-signal-safe handler (it records the signal and raises the flag) and unblocks both
///    signals in the calling thread only, so they are delivered there and interrupt no library
///    thread (Fast DDS's shared-memory listeners do not expect EINTR). Threads that the calling
///    thread creates after arm_here() must block the signals themselves (block_stop_signals).
class SignalStopper {
 public:
  enum class Mode { kThread, kHandler };
  explicit SignalStopper(StopFlag& flag, Mode mode = Mode::kThread);
  ~SignalStopper();
  SignalStopper(const SignalStopper&) = delete;
  SignalStopper& operator=(const SignalStopper&) = delete;

  /// kHandler: installs the handler and unblocks SIGINT/SIGTERM in the calling thread. A signal
  /// that arrived since construction (pending) is delivered now. No-op in kThread mode.
  void arm_here();

  /// The signal that raised the flag, or 0.
  int received_signal() const;

 private:
  StopFlag& flag_;
  Mode mode_;
  bool armed_ = false;
  std::atomic<int> signal_{0};
  std::thread thread_;
};

/// Blocks SIGINT and SIGTERM in the calling thread (for threads started after
/// SignalStopper::arm_here()); returns false on failure.
bool block_stop_signals();

/// Asks the kernel to send SIGTERM to this process when its parent exits (PR_SET_PDEATHSIG), so
/// children of a killed supervisor do not linger. Returns false if the parent is already gone.
bool exit_with_parent();

}  // namespace coop::runtime
