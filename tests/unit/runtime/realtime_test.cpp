#include "coop/runtime/realtime.hpp"

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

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

TEST(CpuList, ParsesTheKernelsListForm) {
  EXPECT_EQ(parse_cpu_list("1"), (std::vector<int>{1}));
  EXPECT_EQ(parse_cpu_list("0-2"), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(parse_cpu_list("5,0,2-3,3"), (std::vector<int>{0, 2, 3, 5}));  // sorted, no repeats
  EXPECT_EQ(parse_cpu_list("1023"), (std::vector<int>{1023}));
  EXPECT_EQ(cpu_list_text({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
  EXPECT_EQ(cpu_list_text(parse_cpu_list("3,1-2")), "1-3");
  EXPECT_EQ(cpu_list_text({}), "");
}

TEST(CpuList, NamesWhatIsWrong) {
  const auto error_of = [](const std::string& text) {
    try {
      parse_cpu_list(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of("").find("CPU list is empty"), std::string::npos);
  EXPECT_NE(error_of("1,").find("'1,' has an empty item"), std::string::npos);
  EXPECT_NE(error_of(",1").find("has an empty item"), std::string::npos);
  EXPECT_NE(error_of("a").find("'a' is not a CPU number or a range N-M"), std::string::npos);
  EXPECT_NE(error_of("1-").find("'1-' is not a CPU number"), std::string::npos);
  EXPECT_NE(error_of("-1").find("'-1' is not a CPU number"), std::string::npos);
  EXPECT_NE(error_of("0-1-2").find("'0-1-2' is not a CPU number"), std::string::npos);
  EXPECT_NE(error_of(" 1").find("is not a CPU number"), std::string::npos);
  EXPECT_NE(error_of("3-1").find("range '3-1' runs backwards"), std::string::npos);
  EXPECT_NE(error_of("1024").find("CPU 1024 is not below the kernel's limit, 1024"),
            std::string::npos);
  EXPECT_NE(error_of("99999999999").find("is not below the kernel's limit"), std::string::npos);
}

// The mask a thread sets is what threads it creates afterwards start with: what keeps a process's
// Fast DDS threads on its CPUs when the agent calls this before creating its participant.
TEST(CpuAffinity, ThreadsCreatedAfterwardsInheritIt) {
  const std::vector<int> available = available_cpus();
  ASSERT_FALSE(available.empty());
  const std::string last = std::to_string(available.back());
  const std::string before = describe_cpu_affinity();
  std::string error = "not run";
  std::string self;
  std::string child;
  std::thread t([&] {
    error = set_cpu_affinity(last);
    self = describe_cpu_affinity();
    std::thread inner([&] { child = describe_cpu_affinity(); });
    inner.join();
  });
  t.join();
  EXPECT_EQ(error, "");
  EXPECT_EQ(self, last);
  EXPECT_EQ(child, last);
  EXPECT_EQ(describe_cpu_affinity(), before);  // the test's own thread is untouched
  EXPECT_EQ(available_cpus(), available);
}

TEST(CpuAffinity, ACpuThisProcessMayNotHaveIsRefusedAndChangesNothing) {
  const std::vector<int> available = available_cpus();
  ASSERT_FALSE(available.empty());
  const std::string missing = std::to_string(available.back() + 1);
  const std::string wanted = std::to_string(available.front()) + "," + missing;
  const std::string before = describe_cpu_affinity();
  EXPECT_EQ(can_use_cpus(cpu_list_text(available)), "");
  const std::string expected =
      "CPU " + missing +
      " is not one this process may run on here (it may: " + cpu_list_text(available) + ")";
  EXPECT_EQ(can_use_cpus(wanted), expected);
  std::string error;
  std::string after;
  std::thread t([&] {
    error = set_cpu_affinity(wanted);  // the kernel would take it, and drop the missing CPU
    after = describe_cpu_affinity();
  });
  t.join();
  EXPECT_EQ(error, expected);
  EXPECT_EQ(after, before);
  EXPECT_NE(set_cpu_affinity("x").find("'x' is not a CPU number"), std::string::npos);
  EXPECT_EQ(set_cpu_affinity(""), "");  // no list: the affinity stays
  EXPECT_EQ(describe_cpu_affinity(), before);
}

}  // namespace
}  // namespace coop::runtime
