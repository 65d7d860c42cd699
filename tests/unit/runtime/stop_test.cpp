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

}  // namespace
}  // namespace coop::runtime
