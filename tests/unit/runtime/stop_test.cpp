#include "coop/runtime/stop.hpp"

#include <signal.h>

#include <thread>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

using namespace std::chrono_literals;

TEST(StopFlag, WaitUntilTimesOutWithoutRequest) {
  StopFlag f;
  EXPECT_FALSE(f.wait_until(std::chrono::steady_clock::now() + 5ms));
  EXPECT_FALSE(f.requested());
}

TEST(StopFlag, RequestWakesWaiters) {
  StopFlag f;
  std::thread t([&] { f.wait(); });
  std::this_thread::sleep_for(5ms);
  f.request();
  t.join();
  EXPECT_TRUE(f.requested());
  EXPECT_TRUE(f.wait_until(std::chrono::steady_clock::now() + 10s));
}

TEST(SignalStopper, SigtermRaisesTheFlag) {
  StopFlag f;
  SignalStopper stopper(f);
  kill(getpid(), SIGTERM);
  EXPECT_TRUE(f.wait_until(std::chrono::steady_clock::now() + 5s));
  EXPECT_EQ(stopper.received_signal(), SIGTERM);
}

TEST(SignalStopper, HandlerModeDeliversOnlyOnceArmed) {
  StopFlag f;
  SignalStopper stopper(f, SignalStopper::Mode::kHandler);
  pthread_kill(pthread_self(), SIGTERM);  // blocked: pending, nothing happens yet
  EXPECT_FALSE(f.wait_until(std::chrono::steady_clock::now() + 20ms));
  EXPECT_EQ(stopper.received_signal(), 0);
  stopper.arm_here();  // unblocked here: the pending signal runs the handler
  EXPECT_TRUE(f.wait_until(std::chrono::steady_clock::now() + 5s));
  EXPECT_EQ(stopper.received_signal(), SIGTERM);
}

TEST(SignalStopper, HandlerWakesAWaiterOnAnotherThread) {
  StopFlag f;
  SignalStopper stopper(f, SignalStopper::Mode::kHandler);
  // Started after the constructor: it inherits the block, so the signal goes to this thread.
  std::thread waiter([&] { f.wait(); });
  stopper.arm_here();
  kill(getpid(), SIGINT);
  waiter.join();
  EXPECT_TRUE(f.requested());
  EXPECT_EQ(stopper.received_signal(), SIGINT);
}

}  // namespace
}  // namespace coop::runtime
