// Process-level tests of the robot agents (coop_uav, coop_ugv) against coop_sim: a lockstep run
// of the simulator with the UAV agent and two UGV agents is bit-identical when repeated (issue 5
// item 4), in dynamic and in ideal-kinematics mode; in real time they come up, make their robots
// safe without commands and stop cleanly. The velocity commands come from a stub controller
// inside this test process that takes part in the lockstep protocol like any agent.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string write_file(const std::string& name, const std::string& text) {
  return coop::testing::write_scenario_file("robots-" + name, text);
}

// Dynamic mode: noisy sensors, gusty wind, a cylinder ahead of UGV 1.
const char* kDynamic = R"(name: "robots_dynamic"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.3 } heading_rad: 1.0 }
obstacles { center_m { x: 0.9 y: 0 } radius_m: 0.1 }
wind { mean_m_s { x: 0.5 y: 0 z: 0 } turbulence_sigma_m_s: 0.2 gust_rate_hz: 0.2 gust_peak_m_s: 1 }
seed: 5
)";

const char* kIdeal = R"(name: "robots_ideal"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.3 } heading_rad: 1.0 }
obstacles { center_m { x: 0.9 y: 0 } radius_m: 0.1 }
ideal_kinematics: true
ideal_sensors: true
seed: 5
)";

constexpr double kUavVx = 0.3;
constexpr double kUavVy = -0.2;
constexpr double kUavVz = 0.1;
constexpr double kUgvV = 0.1;

/// A stub controller inside the test process: publishes constant velocity commands for the UAV
/// and UGVs 1 and 2 at every step, as a lockstep agent named "commander".
class Commander {
 public:
  Commander(int domain, bool lockstep) {
    thread_ = std::thread([this, domain, lockstep] { run(domain, lockstep); });
  }
  ~Commander() {
    stop_.request();
    thread_.join();
  }
  std::uint64_t steps() const { return steps_.load(); }
  /// Whether its command writers have matched at least this many readers each (the agents' ones
  /// that consume its output of a tick: a reader matched only after tick 1's command was written
  /// would never get it, and stall that tick until the lockstep timeout).
  bool matched(int uav_readers, int ugv_readers) const {
    return uav_matched_.load() >= uav_readers && ugv_matched_.load() >= ugv_readers;
  }

 private:
  void run(int domain, bool lockstep) {
    dds::CommonOptions options;
    options.domain = domain;
    options.name = "commander";
    options.status_rate_hz = 0.0;
    options.time_mode = lockstep ? "lockstep" : "realtime";
    dds::Participant participant(dds::ParticipantOptions{domain, "", "", "commander"});
    if (lockstep) {
      participant.set_endpoint_profile_suffix("_lockstep");
    }
    dds::AgentContext ctx("commander", "controller", participant, stop_, options);
    dds::StepDriver driver(ctx, 100.0);
    dds::Writer<coop::UavVelocityCommand> uav(participant, dds::topics::kUavVelocityCmd);
    dds::Writer<coop::UgvVelocityCommand> ugv(participant, dds::topics::kUgvVelocityCmd);
    driver.output(uav);
    driver.output(ugv);
    // Counted on a thread of its own while the driver waits for the simulator's first tick.
    std::thread counter([&] {
      while (!stop_.requested()) {
        uav_matched_.store(uav.matched());
        ugv_matched_.store(ugv.matched());
        stop_.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(10));
      }
    });
    struct Join {
      std::thread& t;
      ~Join() { t.join(); }
    } join{counter};
    coop::UavVelocityCommand u;
    coop::UgvVelocityCommand g;
    driver.run([&](double t) {
      u.header().sim_time_s(t);
      u.velocity_m_s().x(kUavVx);
      u.velocity_m_s().y(kUavVy);
      u.velocity_m_s().z(kUavVz);
      uav.write(u);
      for (std::uint32_t id : {1u, 2u}) {
        g.header().sim_time_s(t);
        g.robot_id(id);
        g.velocity_m_s().x(kUgvV);
        g.velocity_m_s().y(0.0);
        ugv.write(g);
      }
      steps_.fetch_add(1);
    });
  }

  runtime::StopFlag stop_;
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<int> uav_matched_{0};
  std::atomic<int> ugv_matched_{0};
  std::thread thread_;
};

struct TruthLine {
  double t = 0.0;
  double x = 0.0, y = 0.0, z = 0.0;
  std::map<unsigned, std::pair<double, double>> ugvs;  ///< feature point
};

TruthLine parse_line(const std::string& line) {
  std::istringstream in(line);
  TruthLine l;
  double q[4];
  in >> l.t >> l.x >> l.y >> l.z >> q[0] >> q[1] >> q[2] >> q[3];
  unsigned id = 0;
  double x = 0.0, y = 0.0, heading = 0.0;
  while (in >> id >> x >> y >> heading) {
    l.ugvs[id] = {x, y};
  }
  return l;
}

std::vector<TruthLine> parse(const std::string& text) {
  std::vector<TruthLine> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    lines.push_back(parse_line(line));
  }
  return lines;
}

struct TeamRun {
  std::string truth;
  std::string logs;  ///< every agent's output, for failure messages
};

/// One lockstep run: coop_sim, coop_uav, coop_ugv x 2, truth_dump and the commander.
TeamRun run_lockstep_team(const std::string& scenario, bool ideal, const std::string& tag) {
  const int domain = unique_domain();
  const std::string d = std::to_string(domain);
  const std::string out = "/tmp/coop-robots-truth-" + tag + "-" + std::to_string(getpid());
  const std::vector<std::string> lockstep = {
      "--domain", d, "--time-mode", "lockstep", "--lockstep-after", "commander"};
  const auto agent = [&](std::vector<std::string> argv) {
    argv.insert(argv.end(), lockstep.begin(), lockstep.end());
    if (ideal) {
      argv.push_back("--ideal-kinematics");
    }
    return argv;
  };
  TeamRun run;
  std::string agent_logs;
  Commander commander(domain, true);
  Process recorder({bin("tests/integration/truth_dump"), "--domain", d, "--time-mode", "lockstep",
                    "--out", out, "--name", "truth_dump"});
  Process uav(agent({bin("agents/uav/coop_uav")}));
  Process ugv1(agent({bin("agents/ugv/coop_ugv"), "--id", "1", "--x", "0.5", "--y", "0"}));
  Process ugv2(agent(
      {bin("agents/ugv/coop_ugv"), "--id", "2", "--x", "-0.5", "--y", "0.3", "--heading", "1.0"}));
  // The simulator last, once the agents hear the commander, as coopctl launch starts it last.
  const auto heard_by = std::chrono::steady_clock::now() + 30s;
  while (!commander.matched(1, 2) && std::chrono::steady_clock::now() < heard_by) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(commander.matched(1, 2)) << "the agents' command readers never matched";
  Process sim({bin("sim/app/coop_sim"), "--domain", d, "--time-mode", "lockstep", "--scenario",
               scenario, "--duration", "3", "--lockstep-agents",
               "commander,uav,ugv_1,ugv_2,truth_dump"});
  EXPECT_EQ(sim.wait(90s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  for (Process* p : {&uav, &ugv1, &ugv2, &recorder}) {
    p->signal(SIGTERM);
  }
  for (Process* p : {&uav, &ugv1, &ugv2, &recorder}) {
    EXPECT_EQ(p->wait(5s).value_or(-1), 0) << p->stdout_text() << p->stderr_text();
    agent_logs += p->stdout_text() + p->stderr_text();
  }
  run.logs = agent_logs + sim.stdout_text();
  EXPECT_EQ(run.logs.find("lockstep tick"), std::string::npos) << "a lockstep wait timed out:\n"
                                                               << run.logs;
  EXPECT_EQ(agent_logs.find("rejected"), std::string::npos) << agent_logs;
  run.truth = read_file(out);
  std::remove(out.c_str());
  return run;
}

TEST(RobotAgents, DynamicLockstepTeamRunsAreBitIdentical) {
  const std::string scenario = write_file("dynamic", kDynamic);
  const TeamRun a = run_lockstep_team(scenario, false, "dyn-a");
  const TeamRun b = run_lockstep_team(scenario, false, "dyn-b");
  ASSERT_EQ(std::count(a.truth.begin(), a.truth.end(), '\n'), 300) << a.logs;
  EXPECT_EQ(a.truth, b.truth);
  // The agents flew and drove: the UAV at the commanded velocity (after its start-up lag), UGV
  // 1 toward the cylinder (its avoidance keeps it off), UGV 2 straight.
  const std::vector<TruthLine> lines = parse(a.truth);
  const TruthLine& first = lines.front();
  const TruthLine& last = lines.back();
  const double T = last.t - first.t;
  std::printf(
      "[dynamic lockstep] %.2f s: UAV moved (%.3f, %.3f, %.3f) m for v_A T = (%.3f, "
      "%.3f, %.3f) m; UGV 1 x +%.3f m, UGV 2 x +%.3f m\n",
      T, last.x - first.x, last.y - first.y, last.z - first.z, kUavVx * T, kUavVy * T, kUavVz * T,
      last.ugvs.at(1).first - first.ugvs.at(1).first,
      last.ugvs.at(2).first - first.ugvs.at(2).first);
  EXPECT_NEAR(last.x - first.x, kUavVx * T, 0.15);
  EXPECT_NEAR(last.y - first.y, kUavVy * T, 0.15);
  EXPECT_NEAR(last.z - first.z, kUavVz * T, 0.1);
  EXPECT_NEAR(last.ugvs.at(2).first - first.ugvs.at(2).first, kUgvV * T, 0.05);
  EXPECT_GT(last.ugvs.at(1).first - first.ugvs.at(1).first, 0.1);
  EXPECT_NE(a.logs.find("contacts 0"), std::string::npos) << a.logs;
}

/// A lockstep agent played by the test: a participant with the lockstep profiles that
/// acknowledges ticks on coop/sim/step_done under `name`, and a simulator run of 0.3 s (30 ticks)
/// that waits for it.
struct LockstepProbe {
  explicit LockstepProbe(const std::string& probe_name)
      : name(probe_name),
        domain(unique_domain()),
        participant(dds::ParticipantOptions{domain, "", "", probe_name}) {
    participant.set_endpoint_profile_suffix("_lockstep");
    done = std::make_unique<dds::Writer<coop::StepDone>>(participant, dds::topics::kStepDone);
  }
  void acknowledge(std::uint64_t tick) {
    coop::StepDone d;
    d.agent(name);
    d.tick(tick);
    done->write(d);
  }
  std::vector<std::string> sim_command() const {
    return {bin("sim/app/coop_sim"),
            "--domain",
            std::to_string(domain),
            "--time-mode",
            "lockstep",
            "--scenario",
            write_file(name, kIdeal),
            "--duration",
            "0.3",
            "--lockstep-agents",
            name};
  }
  std::string name;
  int domain;
  dds::Participant participant;
  std::unique_ptr<dds::Writer<coop::StepDone>> done;
};

// An agent may announce itself before its clock reader is matched to the simulator's clock
// writer, and the simulator then writes tick 1 before that reader exists for it. The lockstep
// variants of the stream profiles are transient local, so the reader gets the tick when it
// matches, and the agent takes part from tick 1 instead of being dropped after the lockstep
// timeout. The probe here hears the clock only 0.6 s after announcing itself.
TEST(SimLockstep, AnAgentWhoseClockReaderMatchesAfterTickOneStillGetsEveryTick) {
  LockstepProbe probe("late_probe");
  const auto acknowledge = [&](std::uint64_t tick) { probe.acknowledge(tick); };
  Process sim(probe.sim_command());
  const auto started_by = std::chrono::steady_clock::now() + 30s;
  while (sim.stdout_text().find("every agent is here") == std::string::npos &&
         std::chrono::steady_clock::now() < started_by && sim.running()) {
    acknowledge(0);  // the announcement
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_NE(sim.stdout_text().find("every agent is here"), std::string::npos)
      << sim.stdout_text() << sim.stderr_text();
  std::this_thread::sleep_for(600ms);  // tick 1 goes out meanwhile
  std::atomic<std::uint64_t> last_tick{0};
  dds::Reader<coop::SimClock> clock(
      probe.participant, dds::topics::kSimClock,
      [&](const coop::SimClock& c, const eprosima::fastdds::dds::SampleInfo&) {
        last_tick.store(c.tick());
        acknowledge(c.tick());
      });
  ASSERT_EQ(sim.wait(30s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  const std::string out = sim.stdout_text();
  EXPECT_EQ(out.find("no StepDone from late_probe"), std::string::npos) << out;
  EXPECT_EQ(last_tick.load(), 30u) << "every tick of 0.3 s at 100 Hz reached the probe";
}

// The same gap for a tick's data: an agent may announce itself before its input readers are
// matched to the simulator's writers, and tick 1's ground truth is then written before the
// agent's reader exists for the simulator. Transient local again: the reader gets it when it
// matches, and the agent acknowledges tick 1 instead of being dropped. The probe here
// creates its ground-truth reader 0.6 s after the simulator sent tick 1, and acknowledges a tick
// only once it holds the tick's marked ground-truth sample, as StepDriver does.
TEST(SimLockstep, AnAgentWhoseInputReaderMatchesAfterTickOneStillGetsItsMarkedSample) {
  LockstepProbe probe("late_input");
  const auto acknowledge = [&](std::uint64_t tick) { probe.acknowledge(tick); };
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::uint64_t, std::vector<runtime::Mark>> ticks;
  dds::Reader<coop::SimClock> clock(
      probe.participant, dds::topics::kSimClock,
      [&](const coop::SimClock& c, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        ticks.emplace(c.tick(), dds::to_marks(c.marks()));
        cv.notify_all();
      });
  Process sim(probe.sim_command());
  const auto started_by = std::chrono::steady_clock::now() + 30s;
  const auto tick_one_sent = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return ticks.count(1) != 0;
  };
  while (!tick_one_sent() && std::chrono::steady_clock::now() < started_by && sim.running()) {
    acknowledge(0);  // the announcement
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(tick_one_sent()) << sim.stdout_text() << sim.stderr_text();
  std::this_thread::sleep_for(600ms);
  const auto truth_marks = std::make_shared<runtime::MarkTable>();
  dds::Reader<coop::GroundTruth> truth(
      probe.participant, dds::topics::kGroundTruth,
      [](const coop::GroundTruth&, const eprosima::fastdds::dds::SampleInfo&) {});
  truth.set_mark_table(truth_marks);
  const std::string truth_topic(dds::topics::kGroundTruth.info.name);
  const auto is_truth = [&](const runtime::Mark& m) { return m.topic == truth_topic; };
  runtime::StopFlag never;
  std::uint64_t acknowledged = 0;
  std::uint64_t missed = 0;
  while (sim.running() && acknowledged < 30) {
    std::vector<runtime::Mark> marks;
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait_for(lock, 100ms, [&] { return ticks.count(acknowledged + 1) != 0; });
      const auto it = ticks.find(acknowledged + 1);
      if (it == ticks.end()) {
        continue;
      }
      marks = it->second;
    }
    ASSERT_TRUE(std::any_of(marks.begin(), marks.end(), is_truth)) << "tick marks its truth";
    if (!truth_marks->wait(marks, is_truth, std::chrono::steady_clock::now() + 3s, never)) {
      ++missed;  // the simulator has dropped the probe by now: follow it to its newest tick
      std::lock_guard<std::mutex> lock(mutex);
      acknowledged = ticks.rbegin()->first;
      acknowledge(acknowledged);
      continue;
    }
    acknowledge(++acknowledged);
  }
  ASSERT_EQ(sim.wait(30s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  const std::string out = sim.stdout_text();
  EXPECT_EQ(missed, 0u) << "tick 1's ground truth reached the reader created after it";
  EXPECT_EQ(out.find("no StepDone from late_input"), std::string::npos) << out;
  EXPECT_EQ(acknowledged, 30u) << out;
}

TEST(RobotAgents, IdealKinematicsLockstepTeamRunsAreBitIdenticalAndForwardTheCommands) {
  const std::string scenario = write_file("ideal", kIdeal);
  const TeamRun a = run_lockstep_team(scenario, true, "ideal-a");
  const TeamRun b = run_lockstep_team(scenario, true, "ideal-b");
  ASSERT_EQ(std::count(a.truth.begin(), a.truth.end(), '\n'), 300) << a.logs;
  EXPECT_EQ(a.truth, b.truth);
  // Ideal kinematics: the UAV integrates v_A exactly from the tick after the first command; UGV
  // 2's feature point integrates v_G exactly (no obstacle near it).
  const std::vector<TruthLine> lines = parse(a.truth);
  const TruthLine& mid = lines[100];
  const TruthLine& last = lines.back();
  const double T = last.t - mid.t;
  EXPECT_NEAR(last.x - mid.x, kUavVx * T, 1e-9);
  EXPECT_NEAR(last.y - mid.y, kUavVy * T, 1e-9);
  EXPECT_NEAR(last.z - mid.z, kUavVz * T, 1e-9);
  EXPECT_NEAR(last.ugvs.at(2).first - mid.ugvs.at(2).first, kUgvV * T, 1e-9);
  EXPECT_NEAR(last.ugvs.at(2).second - mid.ugvs.at(2).second, 0.0, 1e-9);
}

TEST(RobotAgents, RealtimeWithoutCommandsTheUavHoversAndTheUgvsStop) {
  const std::string scenario = write_file("realtime", kDynamic);
  const int domain = unique_domain();
  const std::string d = std::to_string(domain);
  dds::Participant participant(dds::ParticipantOptions{domain, "", "", "observer"});
  std::mutex mutex;
  std::map<std::string, coop::AgentStatus> status;
  double min_z = 1e9;
  double max_z = -1e9;
  double max_ugv_speed = 0.0;
  dds::Reader<coop::AgentStatus> status_reader(
      participant, dds::topics::kAgentStatus,
      [&](const coop::AgentStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        status[s.agent().to_string()] = s;
      });
  dds::Reader<coop::GroundTruth> truth_reader(
      participant, dds::topics::kGroundTruth,
      [&](const coop::GroundTruth& g, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        if (g.header().sim_time_s() > 1.0) {
          min_z = std::min(min_z, g.uav().position_m().z());
          max_z = std::max(max_z, g.uav().position_m().z());
          for (const auto& u : g.ugvs()) {
            max_ugv_speed = std::max(max_ugv_speed, std::abs(u.linear_speed_m_s()));
          }
        }
      });
  Process uav({bin("agents/uav/coop_uav"), "--domain", d, "--status-rate", "10"});
  Process ugv({bin("agents/ugv/coop_ugv"), "--domain", d, "--id", "1", "--status-rate", "10"});
  Process sim({bin("sim/app/coop_sim"), "--domain", d, "--scenario", scenario, "--duration", "4"});
  EXPECT_EQ(sim.wait(30s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_EQ(status.count("uav"), 1u) << uav.stdout_text();
    ASSERT_EQ(status.count("ugv_1"), 1u) << ugv.stdout_text();
    EXPECT_EQ(status["uav"].state(), coop::AGENT_SAFE);
    EXPECT_EQ(status["uav"].detail().to_string(), "no velocity command yet: hovering");
    EXPECT_EQ(status["ugv_1"].state(), coop::AGENT_SAFE);
    EXPECT_EQ(status["ugv_1"].robot_id(), 1u);
    EXPECT_EQ(status["ugv_1"].detail().to_string(), "no velocity command yet: stopped");
    EXPECT_GT(min_z, 1.4);
    EXPECT_LT(max_z, 1.6);
    EXPECT_EQ(max_ugv_speed, 0.0);
  }
  for (Process* p : {&uav, &ugv}) {
    p->signal(SIGINT);
    EXPECT_EQ(p->wait(2s).value_or(-1), 0) << p->stdout_text() << p->stderr_text();
  }
  // The UAV agent, not the simulator's fail-safe, held it: the sim saw fresh rotor commands.
  EXPECT_NE(sim.stdout_text().find("UAV stale events 0"), std::string::npos) << sim.stdout_text();
}

/// The real-time tracking run of RealtimeTeamTracksTheCommands*, on `scenario_text`; checks
/// that the simulator published its clock at `clock_hz` (sim time).
void track_commands(const std::string& scenario_text, const std::string& tag, double clock_hz) {
  const std::string scenario = write_file(tag, scenario_text);
  const int domain = unique_domain();
  const std::string d = std::to_string(domain);
  dds::Participant participant(dds::ParticipantOptions{domain, "", "", "observer"});
  std::mutex mutex;
  coop::GroundTruth last;
  std::map<std::string, coop::AgentStatus> status;
  dds::Reader<coop::GroundTruth> truth_reader(
      participant, dds::topics::kGroundTruth,
      [&](const coop::GroundTruth& g, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        last = g;
      });
  dds::Reader<coop::AgentStatus> status_reader(
      participant, dds::topics::kAgentStatus,
      [&](const coop::AgentStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        status[s.agent().to_string()] = s;
      });
  std::size_t clock_samples = 0;
  dds::Reader<coop::SimClock> clock_reader(
      participant, dds::topics::kSimClock,
      [&](const coop::SimClock&, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        ++clock_samples;
      });
  Commander commander(domain, false);
  Process uav({bin("agents/uav/coop_uav"), "--domain", d, "--status-rate", "10"});
  Process ugv({bin("agents/ugv/coop_ugv"), "--domain", d, "--id", "2", "--x", "-0.5", "--y", "0.3",
               "--heading", "1.0", "--status-rate", "10"});
  Process sim({bin("sim/app/coop_sim"), "--domain", d, "--scenario", scenario, "--duration", "5"});
  EXPECT_EQ(sim.wait(30s).value_or(-1), 0) << sim.stdout_text() << sim.stderr_text();
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& v = last.uav().velocity_m_s();
    std::printf(
        "[realtime] at %.2f s: UAV velocity (%.3f, %.3f, %.3f) m/s for (%.2f, %.2f, "
        "%.2f); UGV 2 speed %.3f m/s for %.2f\n",
        last.header().sim_time_s(), v.x(), v.y(), v.z(), kUavVx, kUavVy, kUavVz,
        last.ugvs().size() > 1 ? last.ugvs()[1].linear_speed_m_s() : -1.0, kUgvV);
    EXPECT_NEAR(v.x(), kUavVx, 0.1);
    EXPECT_NEAR(v.y(), kUavVy, 0.1);
    EXPECT_NEAR(v.z(), kUavVz, 0.1);
    ASSERT_EQ(last.ugvs().size(), 2u);
    EXPECT_NEAR(last.ugvs()[1].linear_speed_m_s(), kUgvV, 0.01);
    EXPECT_EQ(last.ugvs()[0].linear_speed_m_s(), 0.0);  // no agent for UGV 1: the sim stops it
    EXPECT_EQ(status["uav"].state(), coop::AGENT_RUNNING) << status["uav"].detail().to_string();
    EXPECT_EQ(status["ugv_2"].state(), coop::AGENT_RUNNING) << status["ugv_2"].detail().to_string();
    EXPECT_EQ(status["uav"].rejected_inputs(), 0u) << uav.stdout_text();
    EXPECT_EQ(status["ugv_2"].rejected_inputs(), 0u) << ugv.stdout_text();
    // 5 s of sim time (the observer may miss the first samples while it matches).
    EXPECT_LE(clock_samples, static_cast<std::size_t>(5.0 * clock_hz) + 1);
    EXPECT_GE(clock_samples, static_cast<std::size_t>(4.0 * clock_hz));
  }
  for (Process* p : {&uav, &ugv}) {
    p->signal(SIGTERM);
    EXPECT_EQ(p->wait(2s).value_or(-1), 0) << p->stdout_text() << p->stderr_text();
  }
  // The robots' commands stayed fresh in the simulator's time: the agents' sim time, carried on
  // between clock samples, kept up with it.
  EXPECT_NE(sim.stdout_text().find("UAV stale events 0, UGV stale events 0"), std::string::npos)
      << sim.stdout_text();
}

TEST(RobotAgents, RealtimeTeamTracksTheCommands) {
  track_commands(kDynamic, "realtime-cmd", 100.0);
}

// The large-team rates (scenario rates { clock_hz }): the simulator's clock at 50 Hz, the
// agents carry sim time on between its samples (and no input goes stale when it stops).
TEST(RobotAgents, RealtimeTeamTracksTheCommandsWithAFiftyHertzClock) {
  track_commands(std::string(kDynamic) + "rates { clock_hz: 50 }\n", "realtime-clock50", 50.0);
}

TEST(RobotAgents, UgvWithoutIdFailsAtStartUp) {
  Process ugv({bin("agents/ugv/coop_ugv"), "--domain", std::to_string(unique_domain())});
  EXPECT_EQ(ugv.wait(10s).value_or(-1), 1);
  EXPECT_NE(ugv.stderr_text().find("--id I is required"), std::string::npos) << ugv.stderr_text();
  Process bad({bin("agents/ugv/coop_ugv"), "--domain", std::to_string(unique_domain()), "--id", "1",
               "--oa-policy", "zigzag"});
  EXPECT_EQ(bad.wait(10s).value_or(-1), 1);
  EXPECT_NE(bad.stderr_text().find("known: none, radial, radial_tangential"), std::string::npos)
      << bad.stderr_text();
}

}  // namespace
}  // namespace coop::testing
