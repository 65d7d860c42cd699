#include "coop/runtime/realtime.hpp"

#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

TEST(FifoPriority, ZeroLeavesTheNormalPolicy) {
  std::string error = "not run";
  std::string policy;
  std::thread t([&] {
    error = set_fifo_priority(0);
    policy = describe_scheduling();
  });
  t.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(policy, "SCHED_OTHER 0");
}

TEST(FifoPriority, OutOfRangeIsRefusedAndChangesNothing) {
  for (int bad : {-1, kMaxFifoPriority + 1, 1000}) {
    std::string error;
    std::string policy;
    std::thread t([&] {
      error = set_fifo_priority(bad);
      policy = describe_scheduling();
    });
    t.join();
    EXPECT_NE(error.find("is not in 1..98"), std::string::npos) << bad << ": " << error;
    EXPECT_EQ(policy, "SCHED_OTHER 0") << bad;
  }
}

// A thread created after the call inherits the policy: what makes a process's Fast DDS threads
// real-time when the agent calls this before creating its participant.
TEST(FifoPriority, ThreadsCreatedAfterwardsInheritIt) {
  std::string error;
  std::string self;
  std::string child;
  std::thread t([&] {
    error = set_fifo_priority(3);
    self = describe_scheduling();
    std::thread inner([&] { child = describe_scheduling(); });
    inner.join();
  });
  t.join();
  if (error.find("Operation not permitted") != std::string::npos) {
    EXPECT_NE(error.find("CAP_SYS_NICE"), std::string::npos) << error;
    GTEST_SKIP() << "no permission for SCHED_FIFO here (not root): " << error;
  }
  ASSERT_EQ(error, "");
  EXPECT_EQ(self, "SCHED_FIFO 3");
  EXPECT_EQ(child, "SCHED_FIFO 3");
  EXPECT_EQ(describe_scheduling(), "SCHED_OTHER 0");  // the test's own thread is untouched
}

TEST(FifoPriority, CanSetTriesOnAThreadOfItsOwn) {
  EXPECT_NE(can_set_fifo_priority(kMaxFifoPriority + 1).find("is not in 1..98"), std::string::npos);
  const std::string error = can_set_fifo_priority(3);
  if (error.find("Operation not permitted") != std::string::npos) {
    GTEST_SKIP() << "no permission for SCHED_FIFO here (not root): " << error;
  }
  EXPECT_EQ(error, "");
  EXPECT_EQ(describe_scheduling(), "SCHED_OTHER 0");  // the caller keeps its policy
}

}  // namespace
}  // namespace coop::runtime
