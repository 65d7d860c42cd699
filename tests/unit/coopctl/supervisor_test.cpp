#include "supervisor.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include <gtest/gtest.h>

namespace coop::coopctl {
namespace {

using namespace std::chrono_literals;

std::string temp_dir() {
  char t[] = "/tmp/coop-sup-XXXXXX";
  return mkdtemp(t);
}

std::vector<ExitEvent> wait_events(Supervisor& s, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto e = s.poll();
    if (!e.empty()) return e;
    std::this_thread::sleep_for(5ms);
  }
  return {};
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int exit_code(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(SpawnChild, EnvironmentLogAndProcessGroupAsAsked) {
  const std::string dir = temp_dir();
  const std::string log = dir + "/child.log";
  std::ofstream(log) << "old line\n";
  SpawnOptions o;
  o.env = {"COOP_SPAWN_TEST=42"};
  o.own_process_group = true;
  const pid_t pid = spawn_child(
      {"/bin/sh", "-c", "echo env=$COOP_SPAWN_TEST; cut -d' ' -f5 /proc/$$/stat; exit 3"}, log, o);
  EXPECT_EQ(exit_code(pid), 3);
  const std::string text = read_all(log);
  EXPECT_EQ(text.find("old line"), std::string::npos) << "truncated by default: " << text;
  EXPECT_NE(text.find("env=42"), std::string::npos) << text;
  EXPECT_NE(text.find(std::to_string(pid)), std::string::npos) << "its own group: " << text;

  SpawnOptions append;
  append.append_log = true;
  const pid_t again =
      spawn_child({"/bin/sh", "-c", "echo second; echo env=$COOP_SPAWN_TEST"}, log, append);
  EXPECT_EQ(exit_code(again), 0);
  const std::string both = read_all(log);
  EXPECT_NE(both.find("env=42"), std::string::npos) << both;
  EXPECT_NE(both.find("second\nenv=\n"), std::string::npos) << "no extra environment: " << both;
  std::filesystem::remove_all(dir);
}

TEST(SpawnChild, AMissingProgramExits127) {
  const std::string dir = temp_dir();
  EXPECT_EQ(exit_code(spawn_child({"/nonexistent/program"}, dir + "/x.log")), 127);
  EXPECT_THROW(spawn_child({}, dir + "/x.log"), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(Supervisor, LogsOutputPerProcess) {
  const std::string dir = temp_dir();
  Supervisor s(dir);
  s.start({"echoer", "test", {"/bin/sh", "-c", "echo hello from echoer"}, false});
  const auto e = wait_events(s, 5s);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].code, 0);
  EXPECT_EQ(s.last_log_line("echoer"), "hello from echoer");
}

TEST(Supervisor, RestartsFailingProcessesUpToTheLimit) {
  Supervisor s(temp_dir(), 2);
  s.start({"failer", "test", {"/bin/sh", "-c", "exit 3"}, true});
  int restarts = 0;
  int final_code = -1;
  for (int i = 0; i < 3; ++i) {
    for (const auto& e : wait_events(s, 5s)) {
      EXPECT_EQ(e.code, 3);
      restarts += e.restarted ? 1 : 0;
      final_code = e.restarted ? final_code : e.code;
    }
  }
  EXPECT_EQ(restarts, 2);
  EXPECT_EQ(final_code, 3);
  EXPECT_FALSE(s.running("failer"));
}

// A restarted process learns that it joins a running team (runtime::rejoining: its lockstep
// readers of periodic data then take no history); the first start does not.
TEST(Supervisor, OnlyARestartedProcessIsToldItRejoins) {
  const std::string dir = temp_dir();
  Supervisor s(dir, 1);
  s.start(
      {"rejoiner", "test", {"/bin/sh", "-c", "echo rejoin=${COOP_REJOIN:-unset}; exit 3"}, true});
  for (int i = 0; i < 2; ++i) {
    wait_events(s, 5s);
  }
  EXPECT_FALSE(s.running("rejoiner"));
  EXPECT_EQ(read_all(dir + "/rejoiner.log"), "rejoin=unset\nrejoin=1\n");
}

TEST(Supervisor, RestartWaitsForTheDelay) {
  Supervisor s(temp_dir(), 5, 300ms);
  s.start({"crasher", "test", {"/bin/sh", "-c", "exit 1"}, true});
  const auto e = wait_events(s, 5s);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_TRUE(e[0].restarted);
  EXPECT_FALSE(s.running("crasher")) << "not before the delay";
  std::this_thread::sleep_for(350ms);
  s.poll();
  EXPECT_EQ(s.restarts("crasher"), 1);
  s.stop_all(1s);
}

TEST(Supervisor, CleanExitIsNotRestarted) {
  Supervisor s(temp_dir());
  s.start({"ok", "test", {"/bin/true"}, true});
  const auto e = wait_events(s, 5s);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_FALSE(e[0].restarted);
}

TEST(Supervisor, StopAllTerminatesAndKillsStragglers) {
  Supervisor s(temp_dir());
  s.start({"sleeper", "test", {"/bin/sleep", "30"}, false});
  s.start({"stubborn", "test", {"/bin/sh", "-c", "trap '' TERM; sleep 30"}, false});
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(s.running_count(), 2u);
  const auto codes = s.stop_all(300ms);
  EXPECT_EQ(codes.at("sleeper"), 128 + SIGTERM);
  EXPECT_EQ(codes.at("stubborn"), 128 + SIGKILL);
  EXPECT_EQ(s.running_count(), 0u);
}

TEST(Supervisor, MissingExecutableIsAClearError) {
  Supervisor s(temp_dir());
  try {
    s.start({"ghost", "test", {"/nonexistent/coop_ghost"}, false});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/coop_ghost"), std::string::npos);
  }
}

TEST(Supervisor, InjectedKillRestartsAfterTheGivenDelayWhateverThePolicy) {
  const std::string dir = temp_dir();
  Supervisor s(dir);
  s.start({"sleeper", "test", {"/bin/sleep", "30"}, false});  // policy: never restart
  const pid_t before = s.pid("sleeper");
  ASSERT_GT(before, 0);
  ASSERT_TRUE(s.inject("sleeper", SIGKILL, 200ms, "test"));
  const auto e = wait_events(s, 5s);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].code, 128 + SIGKILL);
  EXPECT_TRUE(e[0].restarted);
  EXPECT_FALSE(s.running("sleeper")) << "not before the delay";
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!s.running("sleeper") && std::chrono::steady_clock::now() < deadline) {
    s.poll();
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(s.running("sleeper"));
  EXPECT_NE(s.pid("sleeper"), before);
  std::vector<std::string> kinds;
  for (const auto& n : s.take_notes()) kinds.push_back(n.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{"start", "fault", "exit", "restart"}));
  EXPECT_FALSE(s.inject("nobody", SIGKILL, std::nullopt, "test"));
}

TEST(Supervisor, InjectedStopIsContinuedAfterTheDelayAndStopAllEndsAStoppedChild) {
  const std::string dir = temp_dir();
  Supervisor s(dir);
  s.start({"sleeper", "test", {"/bin/sleep", "30"}, false});
  const pid_t pid = s.pid("sleeper");
  ASSERT_TRUE(s.inject("sleeper", SIGSTOP, 150ms, "test"));
  const auto state = [pid] {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::string a, b, st;
    in >> a >> b >> st;
    return st;
  };
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(state(), "T") << "stopped";
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (state() == "T" && std::chrono::steady_clock::now() < deadline) {
    s.poll();
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_NE(state(), "T") << "continued";
  ASSERT_TRUE(s.inject("sleeper", SIGSTOP, std::nullopt, "test"));  // stays stopped
  const auto t0 = std::chrono::steady_clock::now();
  const auto codes = s.stop_all(2000ms);
  EXPECT_EQ(codes.at("sleeper"), 128 + SIGTERM) << "SIGTERM reached it (it was continued)";
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1500ms);
}

}  // namespace
}  // namespace coop::coopctl
