#include "coop/runtime/stop.hpp"

#include <linux/futex.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <ctime>
#include <stdexcept>

namespace coop::runtime {

namespace {

static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t) &&
                  std::atomic<std::uint32_t>::is_always_lock_free,
              "the stop word must be a plain futex word");

std::uint32_t* futex_word(std::atomic<std::uint32_t>& word) {
  return reinterpret_cast<std::uint32_t*>(&word);
}

/// FUTEX_WAIT while the word is 0, at most `timeout` (nullptr: no limit). Returns on a wake, a
/// signal, a timeout or a word that is no longer 0; the caller re-checks.
void futex_wait(std::atomic<std::uint32_t>& word, const timespec* timeout) {
  syscall(SYS_futex, futex_word(word), FUTEX_WAIT_PRIVATE, 0U, timeout, nullptr, 0);
}

}  // namespace

void StopFlag::request() {
  word_.store(1, std::memory_order_release);
  syscall(SYS_futex, futex_word(word_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

bool StopFlag::wait_until(std::chrono::steady_clock::time_point deadline) {
  for (;;) {
    if (requested()) {
      return true;
    }
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) {
      return false;
    }
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    const timespec timeout{static_cast<time_t>(ns / 1000000000),
                           static_cast<long>(ns % 1000000000)};
    futex_wait(word_, &timeout);  // relative, on CLOCK_MONOTONIC like steady_clock
  }
}

void StopFlag::wait() {
  while (!requested()) {
    futex_wait(word_, nullptr);
  }
}

namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);  // internal: wakes the waiter thread at destruction
  return set;
}

// kHandler: the one armed stopper of the process (a handler has no argument).
std::atomic<StopFlag*> g_flag{nullptr};
std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  if (StopFlag* flag = g_flag.load()) {
    flag->request();  // an atomic store and a futex wake: async-signal-safe
  }
}

}  // namespace

bool block_stop_signals() {
  const sigset_t set = stop_signals();
  return pthread_sigmask(SIG_BLOCK, &set, nullptr) == 0;
}

SignalStopper::SignalStopper(StopFlag& flag, Mode mode) : flag_(flag), mode_(mode) {
  if (!block_stop_signals()) {
    throw std::runtime_error("cannot block SIGINT/SIGTERM");
  }
  if (mode_ == Mode::kHandler) {
    return;
  }
  const sigset_t set = stop_signals();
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

void SignalStopper::arm_here() {
  if (mode_ != Mode::kHandler || armed_) {
    return;
  }
  g_signal.store(0);
  g_flag.store(&flag_);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
  armed_ = true;
}

int SignalStopper::received_signal() const {
  return mode_ == Mode::kHandler ? (armed_ ? g_signal.load() : 0) : signal_.load();
}

SignalStopper::~SignalStopper() {
  if (mode_ == Mode::kThread) {
    pthread_kill(thread_.native_handle(), SIGUSR2);
    thread_.join();
    return;
  }
  if (armed_) {
    // Blocked again first: a late signal stays pending instead of killing the process while
    // the default action is restored.
    block_stop_signals();
    struct sigaction sa {};
    sa.sa_handler = SIG_DFL;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    g_flag.store(nullptr);
  }
}

bool exit_with_parent() {
  const pid_t parent = getppid();
  if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) {
    return false;
  }
  return getppid() == parent && parent != 1;
}

}  // namespace coop::runtime
