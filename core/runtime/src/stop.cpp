#include "coop/runtime/stop.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <stdexcept>

namespace coop::runtime {

void StopFlag::request() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    requested_.store(true, std::memory_order_release);
  }
  cv_.notify_all();
}

bool StopFlag::wait_until(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_until(lock, deadline, [this] { return requested(); });
}

void StopFlag::wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return requested(); });
}

namespace {
sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);  // internal: wakes the waiter at destruction
  return set;
}
}  // namespace

SignalStopper::SignalStopper(StopFlag& flag) : flag_(flag) {
  const sigset_t set = stop_signals();
  if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) {
    throw std::runtime_error("cannot block SIGINT/SIGTERM");
  }
  thread_ = std::thread([this, set] {
    for (;;) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0) {
        continue;
      }
      if (sig == SIGUSR2) {
        return;
      }
      signal_.store(sig);
      flag_.request();
    }
  });
}

SignalStopper::~SignalStopper() {
  pthread_kill(thread_.native_handle(), SIGUSR2);
  thread_.join();
}

bool exit_with_parent() {
  const pid_t parent = getppid();
  if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) {
    return false;
  }
  return getppid() == parent && parent != 1;
}

}  // namespace coop::runtime
