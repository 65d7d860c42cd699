// Process-level tests of coop_sim: scenario errors, realtime publication, and lockstep
// determinism (two lockstep runs with the same seed record bit-identical ground truth).
#include <signal.h>

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string sim() { return bin("sim/app/coop_sim"); }
std::string dump() { return bin("tests/integration/truth_dump"); }

std::string write_scenario(const std::string& name, const std::string& text) {
  return coop::testing::write_scenario_file(name, text);
}

const char* kWindy = R"(name: "windy"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.2 } }
obstacles { center_m { x: 2 y: 0 } radius_m: 0.2 }
wind { mean_m_s { x: 0.3 y: 0 z: 0 } turbulence_sigma_m_s: 0.3 gust_rate_hz: 0.5 gust_peak_m_s: 1 }
seed: 11
)";

std::string run_lockstep(const std::string& scenario, const std::string& tag, unsigned seed) {
  const std::string domain = std::to_string(unique_domain());
  const std::string out = "/tmp/coop-truth-" + tag + "-" + std::to_string(getpid()) + ".txt";
  Process recorder({dump(), "--domain", domain, "--time-mode", "lockstep", "--out", out, "--name",
                    "truth_dump"});
  Process s({sim(), "--domain", domain, "--time-mode", "lockstep", "--scenario", scenario,
             "--duration", "2", "--lockstep-agents", "truth_dump", "--seed", std::to_string(seed)});
  const auto rc = s.wait(60s);
  EXPECT_EQ(rc.value_or(-1), 0) << s.stdout_text() << s.stderr_text();
  recorder.signal(SIGTERM);
  EXPECT_EQ(recorder.wait(5s).value_or(-1), 0) << recorder.stderr_text();
  EXPECT_EQ(s.stdout_text().find("lockstep tick"), std::string::npos)
      << "a lockstep wait timed out:\n"
      << s.stdout_text();
  return read_file(out);
}

TEST(SimProcess, LockstepRunsWithTheSameSeedAreBitIdentical) {
  const std::string scenario = write_scenario("windy", kWindy);
  const std::string a = run_lockstep(scenario, "a", 11);
  const std::string b = run_lockstep(scenario, "b", 11);
  // 2 s of ground truth at 100 Hz.
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 200) << a.substr(0, 400);
  EXPECT_EQ(a, b);
  const std::string c = run_lockstep(scenario, "c", 12);
  EXPECT_NE(a, c) << "a different seed must change the wind and so the trajectory";
}

TEST(SimProcess, MalformedScenarioFailsNamingFileLineAndField) {
  const std::string path =
      write_scenario("bad", "name: \"bad\"\nobstacles { center_m { x: 1 } radius_m: -1 }\n");
  Process s({sim(), "--domain", std::to_string(unique_domain()), "--scenario", path});
  EXPECT_EQ(s.wait(10s).value_or(-1), 1);
  EXPECT_NE(s.stderr_text().find(path + ":2:"), std::string::npos) << s.stderr_text();
  EXPECT_NE(s.stderr_text().find("obstacles[0].radius_m: must be > 0"), std::string::npos)
      << s.stderr_text();
}

TEST(SimProcess, ImpossibleWorldIsRejectedBeforeRunning) {
  // A UGV starting inside an obstacle.
  const std::string path = write_scenario(
      "overlap",
      "name: \"o\"\nugvs { id: 1 position_m { x: 1 y: 0 } }\nobstacles { center_m { x: 1 "
      "y: 0 } radius_m: 0.3 }\n");
  Process s({sim(), "--domain", std::to_string(unique_domain()), "--scenario", path});
  EXPECT_EQ(s.wait(10s).value_or(-1), 1);
  EXPECT_NE(s.stderr_text().find("start-up failed"), std::string::npos) << s.stderr_text();
  EXPECT_EQ(s.stdout_text().find("state running"), std::string::npos);
}

TEST(SimProcess, LockstepWithAMissingAgentFailsWithItsName) {
  const std::string path = write_scenario("windy2", kWindy);
  Process s({sim(), "--domain", std::to_string(unique_domain()), "--time-mode", "lockstep",
             "--scenario", path, "--lockstep-agents", "ghost", "--lockstep-start-timeout", "1"});
  EXPECT_EQ(s.wait(20s).value_or(-1), 1);
  EXPECT_NE(s.stderr_text().find("never announced themselves"), std::string::npos)
      << s.stderr_text();
  EXPECT_NE(s.stderr_text().find("ghost"), std::string::npos);
}

}  // namespace
}  // namespace coop::testing
