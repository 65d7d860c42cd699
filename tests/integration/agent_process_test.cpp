// Process-level tests of the foundation: real coop processes exchanging samples over DDS,
// clean shutdown on signals, and start-up failures with a one-line reason.
#include <sched.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "coop/runtime/realtime.hpp"
#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string heartbeat() { return bin("agents/heartbeat/coop_heartbeat"); }
std::string monitor() { return bin("agents/monitor/coop_monitor"); }

bool wait_for_output(Process& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (p.stdout_text().find(text) != std::string::npos) {
      return true;
    }
    if (!p.running()) {
      return false;
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

/// The thread ids of a running process.
std::vector<pid_t> threads_of(pid_t pid) {
  std::vector<pid_t> tids;
  for (const auto& task :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
    tids.push_back(std::stoi(task.path().filename().string()));
  }
  return tids;
}

class TwoProcessExchange : public ::testing::TestWithParam<std::string> {};

TEST_P(TwoProcessExchange, MonitorReceivesNumberedBeatsWithoutLoss) {
  const std::string domain = std::to_string(unique_domain());
  const std::string profile = GetParam();
  Process hb(
      {heartbeat(), "--domain", domain, "--profile", profile, "--name", "hb_test", "--rate", "50"});
  Process mon({monitor(), "--domain", domain, "--profile", profile, "--expect-agents", "1",
               "--expect-samples", "40", "--timeout", "20", "--period", "0.5"});
  const auto rc = mon.wait(30s);
  ASSERT_TRUE(rc.has_value()) << "monitor did not finish";
  EXPECT_EQ(*rc, 0) << mon.stdout_text() << mon.stderr_text();
  const std::string out = mon.stdout_text();
  EXPECT_NE(out.find("new agent hb_test (role heartbeat"), std::string::npos) << out;
  EXPECT_NE(out.find("expectation met"), std::string::npos) << out;
  // The report line carries the loss count; after discovery nothing is lost on loopback.
  EXPECT_EQ(out.find("lost 1"), std::string::npos) << out;
  hb.signal(SIGTERM);
  EXPECT_EQ(hb.wait(5s).value_or(-1), 0) << hb.stdout_text() << hb.stderr_text();
}

INSTANTIATE_TEST_SUITE_P(Profiles, TwoProcessExchange,
                         ::testing::Values("coop_local", "coop_udp_local", "coop_shm_only"));

class SignalStop : public ::testing::TestWithParam<int> {};

TEST_P(SignalStop, AgentExitsZeroWithinOneSecond) {
  Process hb({heartbeat(), "--domain", std::to_string(unique_domain()), "--rate", "100"});
  ASSERT_TRUE(wait_for_output(hb, "state running", 10s)) << hb.stdout_text() << hb.stderr_text();
  const auto t0 = std::chrono::steady_clock::now();
  hb.signal(GetParam());
  const auto rc = hb.wait(1000ms);
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  ASSERT_TRUE(rc.has_value()) << "still running 1 s after the signal";
  EXPECT_EQ(*rc, 0) << hb.stderr_text();
  EXPECT_LT(elapsed, 1000ms);
  EXPECT_NE(hb.stdout_text().find("stopped on"), std::string::npos) << hb.stdout_text();
}

INSTANTIATE_TEST_SUITE_P(Signals, SignalStop, ::testing::Values(SIGINT, SIGTERM));

// --rt-priority: every thread of the process (the logger's, Fast DDS's) runs under SCHED_FIFO,
// because the policy is set before any of them is created.
TEST(RealtimePriority, EveryThreadOfTheAgentRunsFifoAtThePriority) {
  Process hb({heartbeat(), "--domain", std::to_string(unique_domain()), "--rate", "100",
              "--rt-priority", "7"});
  const bool running = wait_for_output(hb, "state running", 10s);
  if (!running && hb.stderr_text().find("Operation not permitted") != std::string::npos) {
    GTEST_SKIP() << "no permission for SCHED_FIFO here: " << hb.stderr_text();
  }
  ASSERT_TRUE(running) << hb.stdout_text() << hb.stderr_text();
  EXPECT_NE(hb.stdout_text().find("SCHED_FIFO 7"), std::string::npos) << hb.stdout_text();
  const std::vector<pid_t> threads = threads_of(hb.pid());
  for (const pid_t tid : threads) {
    sched_param param{};
    ASSERT_EQ(sched_getparam(tid, &param), 0) << tid;
    EXPECT_EQ(sched_getscheduler(tid), SCHED_FIFO) << "thread " << tid;
    EXPECT_EQ(param.sched_priority, 7) << "thread " << tid;
  }
  EXPECT_GE(threads.size(), 4U) << "the agent and its Fast DDS threads";
  hb.signal(SIGTERM);
  EXPECT_EQ(hb.wait(5s).value_or(-1), 0) << hb.stderr_text();
}

TEST(RealtimePriority, OutOfRangeExitsTwoBeforeStarting) {
  Process hb({heartbeat(), "--rt-priority", "99"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 2);
  EXPECT_NE(hb.stderr_text().find("--rt-priority must be in 0..98"), std::string::npos)
      << hb.stderr_text();
}

// --cpus: every thread of the process (the logger's, Fast DDS's) may run on those CPUs only,
// because the mask is set before any of them is created.
TEST(CpuAffinity, EveryThreadOfTheAgentRunsOnTheGivenCpus) {
  const std::string last = std::to_string(runtime::available_cpus().back());
  Process hb(
      {heartbeat(), "--domain", std::to_string(unique_domain()), "--rate", "100", "--cpus", last});
  ASSERT_TRUE(wait_for_output(hb, "state running", 10s)) << hb.stdout_text() << hb.stderr_text();
  EXPECT_NE(hb.stdout_text().find(", CPUs " + last), std::string::npos) << hb.stdout_text();
  const std::vector<pid_t> threads = threads_of(hb.pid());
  for (const pid_t tid : threads) {
    const std::string status =
        read_file("/proc/" + std::to_string(hb.pid()) + "/task/" + std::to_string(tid) + "/status");
    const std::size_t at = status.find("Cpus_allowed_list:");
    ASSERT_NE(at, std::string::npos) << "thread " << tid;
    const std::size_t from = status.find_first_not_of(" \t", at + 18);
    EXPECT_EQ(status.substr(from, status.find('\n', from) - from), last) << "thread " << tid;
  }
  EXPECT_GE(threads.size(), 4U) << "the agent and its Fast DDS threads";
  hb.signal(SIGTERM);
  EXPECT_EQ(hb.wait(5s).value_or(-1), 0) << hb.stderr_text();
}

TEST(CpuAffinity, AMalformedListExitsTwoAndAMissingCpuExitsOneBeforeStarting) {
  Process bad({heartbeat(), "--cpus", "1-"});
  EXPECT_EQ(bad.wait(10s).value_or(-1), 2);
  EXPECT_NE(bad.stderr_text().find("--cpus: CPU list '1-': '1-' is not a CPU number"),
            std::string::npos)
      << bad.stderr_text();
  const std::string missing = std::to_string(runtime::available_cpus().back() + 1);
  Process none({heartbeat(), "--cpus", missing});
  EXPECT_EQ(none.wait(10s).value_or(-1), 1);
  EXPECT_NE(none.stderr_text().find("start-up failed: --cpus: CPU " + missing +
                                    " is not one this process may run on here"),
            std::string::npos)
      << none.stderr_text();
  EXPECT_EQ(none.stdout_text().find("started:"), std::string::npos) << none.stdout_text();
}

TEST(StartupFailure, MissingProfilesFileGivesOneLineReasonAndExitOne) {
  Process hb({heartbeat(), "--profiles-file", "/nonexistent/coop.xml"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 1);
  const std::string err = hb.stderr_text();
  EXPECT_NE(err.find("profiles file '/nonexistent/coop.xml' not found"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(StartupFailure, MissingProfilesFileFromEnvironment) {
  Process hb({heartbeat()}, {{"COOP_PROFILES_FILE", "/nonexistent/env.xml"}});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 1);
  EXPECT_NE(hb.stderr_text().find("/nonexistent/env.xml"), std::string::npos) << hb.stderr_text();
}

TEST(StartupFailure, UnknownProfileNamed) {
  Process hb({heartbeat(), "--profile", "no_such_profile"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 1);
  EXPECT_NE(hb.stderr_text().find("participant profile 'no_such_profile' not found"),
            std::string::npos)
      << hb.stderr_text();
}

TEST(StartupFailure, BadOptionValueExitsTwo) {
  Process hb({heartbeat(), "--rate", "fast"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 2);
  EXPECT_NE(hb.stderr_text().find("--rate: 'fast' is not a finite number"), std::string::npos)
      << hb.stderr_text();
}

TEST(StartupFailure, UnknownOptionExitsTwo) {
  Process hb({heartbeat(), "--bogus", "1"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 2);
  EXPECT_NE(hb.stderr_text().find("unknown option --bogus"), std::string::npos);
}

TEST(StartupFailure, OutOfRangeDomainRejected) {
  Process hb({heartbeat(), "--domain", "999"});
  EXPECT_EQ(hb.wait(10s).value_or(-1), 1);
  EXPECT_NE(hb.stderr_text().find("domain 999 is outside 0..232"), std::string::npos)
      << hb.stderr_text();
}

TEST(Liveliness, MonitorReportsAKilledAgentWithinTheLease) {
  const std::string domain = std::to_string(unique_domain());
  Process mon({monitor(), "--domain", domain, "--period", "0.2"});
  Process hb({heartbeat(), "--domain", domain, "--name", "hb_victim", "--rate", "20"});
  ASSERT_TRUE(wait_for_output(mon, "new agent hb_victim", 15s)) << mon.stdout_text();
  const auto t0 = std::chrono::steady_clock::now();
  hb.signal(SIGKILL);
  ASSERT_TRUE(hb.wait(2s).has_value());
  // Status lease is 1.5 s (coop_profiles.xml, "status" profile).
  ASSERT_TRUE(wait_for_output(mon, "agent hb_victim lost: liveliness lease expired", 4s))
      << mon.stdout_text();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 3s);
  mon.signal(SIGTERM);
  EXPECT_EQ(mon.wait(5s).value_or(-1), 0);
}

}  // namespace
}  // namespace coop::testing
