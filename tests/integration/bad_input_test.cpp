// Bad input never hurts (issue 8, item 4), proven on every command and estimate topic against
// the real processes. A test publisher injects NaN, +/-Inf, absurd magnitudes, negative or absurd
// validities, future stamps (which, accepted, would shut out every honest sample stamped before
// them) and wrong robot ids; for each sample the test asserts that the consuming agent
//  (a) rejected and counted it: its coop/status rejected_inputs grows by exactly one;
//  (b) never applied it: the ground truth does not move, the controller's output and the
//      weighting gain stay what they were, the localizer keeps tracking, and a valid sample sent
//      afterwards is still applied (nothing latched);
//  (c) ignored an unknown robot id with one warning, however often it came.
// Topics: coop/sim/uav_velocity, coop/sim/ugv_velocity (simulator, ideal kinematics),
// coop/uav/rotor_cmd, coop/ugv/wheel_cmd (simulator, full dynamics), coop/uav/velocity_cmd
// (coop_uav), coop/ugv/velocity_cmd (coop_ugv), coop/localizer/estimates, coop/ugv/oa,
// coop/weighting/gain, coop/mission (coop_controller, and coop_weighting for oa and mission),
// coop/ugv/odometry (coop_localizer).
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "support/eventually.hpp"
#include "support/mission_msg.hpp"
#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;
using eprosima::fastdds::dds::SampleInfo;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string write_scenario(const std::string& tag, const std::string& text) {
  return coop::testing::write_scenario_file("bad-input-" + tag, text);
}

const char* kIdeal = R"(name: "bad_input_ideal"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.3 } heading_rad: 1.0 }
ideal_kinematics: true
ideal_sensors: true
seed: 3
)";

const char* kDynamic = R"(name: "bad_input_dynamic"
uav { position_m { x: 0 y: 0 z: 1.5 } }
ugvs { id: 1 position_m { x: 0.5 y: 0 } }
ugvs { id: 2 position_m { x: -0.5 y: 0.3 } heading_rad: 1.0 }
ideal_sensors: true
seed: 3
)";

using coop::testing::eventually;

std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

/// Everything the test watches: agent statuses, the simulator's clock and ground truth, the
/// controller's task status, the weighting gain and the localizer's estimates.
class Observer {
 public:
  explicit Observer(int domain)
      : participant_(dds::ParticipantOptions{domain, "", "", "bad_input_observer"}),
        status_(participant_, dds::topics::kAgentStatus,
                [this](const AgentStatus& s, const SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  status_of_[s.agent().to_string()] = s;
                }),
        clock_(participant_, dds::topics::kSimClock,
               [this](const SimClock& c, const SampleInfo&) {
                 sim_time_s_.store(c.header().sim_time_s());
               }),
        truth_(participant_, dds::topics::kGroundTruth,
               [this](const GroundTruth& g, const SampleInfo&) {
                 std::lock_guard<std::mutex> lock(mutex_);
                 truths_.push_back(g);
               }),
        task_(participant_, dds::topics::kTaskStatus,
              [this](const TaskStatus& s, const SampleInfo&) {
                std::lock_guard<std::mutex> lock(mutex_);
                tasks_.push_back(s);
              }),
        gain_(participant_, dds::topics::kWeightingGain,
              [this](const WeightingGain& g, const SampleInfo&) {
                std::lock_guard<std::mutex> lock(mutex_);
                if (g.header().sender().to_string() == "weighting") gains_.push_back(g);
              }),
        estimates_(participant_, dds::topics::kEstimates,
                   [this](const RelativeEstimates& e, const SampleInfo&) {
                     std::lock_guard<std::mutex> lock(mutex_);
                     if (e.header().sender().to_string() == "localizer")
                       estimates_seen_.push_back(e);
                   }) {}

  dds::Participant& participant() { return participant_; }
  double sim_time_s() const { return sim_time_s_.load(); }

  std::optional<AgentStatus> status(const std::string& agent) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = status_of_.find(agent);
    if (it == status_of_.end()) return std::nullopt;
    return it->second;
  }
  std::uint64_t rejected(const std::string& agent) {
    const auto s = status(agent);
    return s ? s->rejected_inputs() : 0;
  }
  std::vector<GroundTruth> truths() {
    std::lock_guard<std::mutex> lock(mutex_);
    return truths_;
  }
  std::vector<TaskStatus> tasks() {
    std::lock_guard<std::mutex> lock(mutex_);
    return tasks_;
  }
  std::vector<WeightingGain> gains() {
    std::lock_guard<std::mutex> lock(mutex_);
    return gains_;
  }
  std::vector<RelativeEstimates> estimates() {
    std::lock_guard<std::mutex> lock(mutex_);
    return estimates_seen_;
  }

 private:
  dds::Participant participant_;
  std::mutex mutex_;
  std::map<std::string, AgentStatus> status_of_;
  std::atomic<double> sim_time_s_{0.0};
  std::vector<GroundTruth> truths_;
  std::vector<TaskStatus> tasks_;
  std::vector<WeightingGain> gains_;
  std::vector<RelativeEstimates> estimates_seen_;
  dds::Reader<AgentStatus> status_;
  dds::Reader<SimClock> clock_;
  dds::Reader<GroundTruth> truth_;
  dds::Reader<TaskStatus> task_;
  dds::Reader<WeightingGain> gain_;
  dds::Reader<RelativeEstimates> estimates_;
};

/// Writes `msg` once and asserts that each of `agents` counted exactly one more rejection.
template <class T>
void inject(Observer& obs, dds::Writer<T>& writer, const T& msg,
            const std::vector<std::string>& agents, const std::string& what) {
  SCOPED_TRACE(what);
  std::vector<std::uint64_t> before;
  for (const std::string& a : agents) before.push_back(obs.rejected(a));
  T copy = msg;
  writer.write(copy);
  for (std::size_t i = 0; i < agents.size(); ++i) {
    EXPECT_TRUE(eventually([&] { return obs.rejected(agents[i]) >= before[i] + 1; }, 3000ms))
        << agents[i] << " did not count the rejection of: " << what;
  }
  std::this_thread::sleep_for(60ms);  // a status period: nothing else may have been counted
  for (std::size_t i = 0; i < agents.size(); ++i) {
    EXPECT_EQ(obs.rejected(agents[i]), before[i] + 1) << agents[i] << ": " << what;
  }
}

/// The agents' common options for these tests: fast status, this domain.
std::vector<std::string> agent(const std::string& exe, int domain,
                               std::vector<std::string> extra = {}) {
  std::vector<std::string> argv = {bin(exe), "--domain", std::to_string(domain), "--status-rate",
                                   "20"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

void stop_all(const std::vector<Process*>& processes) {
  for (Process* p : processes) p->signal(SIGTERM);
  for (Process* p : processes) {
    EXPECT_EQ(p->wait(5s).value_or(-1), 0) << p->stdout_text() << p->stderr_text();
  }
}

/// Largest distance any robot moved between two ground-truth samples (NaN counts as infinite).
double largest_motion(const GroundTruth& a, const GroundTruth& b) {
  const auto d3 = [](const Vector3& p, const Vector3& q) {
    return std::sqrt((p.x() - q.x()) * (p.x() - q.x()) + (p.y() - q.y()) * (p.y() - q.y()) +
                     (p.z() - q.z()) * (p.z() - q.z()));
  };
  double m = d3(a.uav().position_m(), b.uav().position_m());
  for (std::size_t i = 0; i < a.ugvs().size() && i < b.ugvs().size(); ++i) {
    const auto& p = a.ugvs()[i].position_m();
    const auto& q = b.ugvs()[i].position_m();
    m = std::max(m, std::hypot(p.x() - q.x(), p.y() - q.y()));
  }
  return std::isfinite(m) ? m : kInf;
}

/// Over every ground-truth sample after sim time `from_s`: the largest motion from the first.
double motion_since(Observer& obs, double from_s) {
  const auto truths = obs.truths();
  const GroundTruth* first = nullptr;
  double m = 0.0;
  for (const GroundTruth& g : truths) {
    if (g.header().sim_time_s() < from_s) continue;
    if (first == nullptr) first = &g;
    m = std::max(m, largest_motion(*first, g));
  }
  return first == nullptr ? kInf : m;
}

/// UGV `id`'s feature point in the latest ground truth.
std::pair<double, double> ugv_at(Observer& obs, std::uint32_t id) {
  const auto truths = obs.truths();
  for (const auto& u : truths.back().ugvs()) {
    if (u.robot_id() == id) return {u.position_m().x(), u.position_m().y()};
  }
  return {kNaN, kNaN};
}

UavVelocityCommand uav_velocity(double t, double vx, double vy, double vz, double yaw_rate,
                                double valid_for) {
  UavVelocityCommand c;
  c.header().sim_time_s(t);
  c.velocity_m_s().x(vx);
  c.velocity_m_s().y(vy);
  c.velocity_m_s().z(vz);
  c.yaw_rate_rad_s(yaw_rate);
  c.valid_for_s(valid_for);
  return c;
}

UgvVelocityCommand ugv_velocity(double t, std::uint32_t id, double vx, double vy,
                                double valid_for) {
  UgvVelocityCommand c;
  c.header().sim_time_s(t);
  c.robot_id(id);
  c.velocity_m_s().x(vx);
  c.velocity_m_s().y(vy);
  c.valid_for_s(valid_for);
  return c;
}

/// The bad UAV velocity commands: every field non-finite, absurd magnitudes and validities, and
/// a valid command stamped far in the future.
std::vector<std::pair<std::string, UavVelocityCommand>> bad_uav_commands(double t) {
  return {
      {"v_x NaN", uav_velocity(t, kNaN, 0, 0, 0, 0.2)},
      {"v_y +Inf", uav_velocity(t, 0, kInf, 0, 0, 0.2)},
      {"v_z -Inf", uav_velocity(t, 0, 0, -kInf, 0, 0.2)},
      {"yaw rate NaN", uav_velocity(t, 0, 0, 0, kNaN, 0.2)},
      {"stamp NaN", uav_velocity(kNaN, 0.2, 0, 0, 0, 0.2)},
      {"valid_for +Inf", uav_velocity(t, 0.2, 0, 0, 0, kInf)},
      {"speed 1e6 m/s", uav_velocity(t, 1e6, 0, 0, 0, 0.2)},
      {"yaw rate 1e3 rad/s", uav_velocity(t, 0, 0, 0, 1e3, 0.2)},
      {"valid_for -1 s", uav_velocity(t, 0.2, 0, 0, 0, -1.0)},
      {"valid_for 1e9 s", uav_velocity(t, 0.2, 0, 0, 0, 1e9)},
      {"stamped 1e6 s ahead", uav_velocity(t + 1e6, 0.2, 0, 0, 0, 0.2)},
  };
}

std::vector<std::pair<std::string, UgvVelocityCommand>> bad_ugv_commands(double t,
                                                                         std::uint32_t id) {
  return {
      {"v_x NaN", ugv_velocity(t, id, kNaN, 0, 0.2)},
      {"v_y +Inf", ugv_velocity(t, id, 0, kInf, 0.2)},
      {"v_x -Inf", ugv_velocity(t, id, -kInf, 0, 0.2)},
      {"stamp NaN", ugv_velocity(kNaN, id, 0.1, 0, 0.2)},
      {"valid_for NaN", ugv_velocity(t, id, 0.1, 0, kNaN)},
      {"speed 1e6 m/s", ugv_velocity(t, id, 1e6, 0, 0.2)},
      {"valid_for -1 s", ugv_velocity(t, id, 0.1, 0, -1.0)},
      {"valid_for 1e9 s", ugv_velocity(t, id, 0.1, 0, 1e9)},
      {"stamped 1e6 s ahead", ugv_velocity(t + 1e6, id, 0.1, 0, 0.2)},
  };
}

/// Sends a valid command at 50 Hz for `duration` (the positive control).
template <class T, class Make>
void send_valid(Observer& obs, dds::Writer<T>& writer, Make make,
                std::chrono::milliseconds duration) {
  const auto end = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < end) {
    T m = make(obs.sim_time_s());
    writer.write(m);
    std::this_thread::sleep_for(20ms);
  }
}

dds::WriterOptions strongest() {
  dds::WriterOptions o;
  o.ownership_strength = 1000;
  return o;
}

TEST(BadInput, SimulatorRefusesBadIdealActuation) {
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string scenario = write_scenario("ideal", kIdeal);
  Process sim(agent("sim/app/coop_sim", domain, {"--scenario", scenario, "--duration", "60"}));
  ASSERT_TRUE(
      eventually([&] { return obs.status("sim").has_value() && obs.sim_time_s() > 0.5; }, 15s))
      << sim.stdout_text() << sim.stderr_text();
  dds::Writer<UavVelocityCommand> uav(obs.participant(), dds::topics::kUavActuation, strongest());
  dds::Writer<UgvVelocityCommand> ugv(obs.participant(), dds::topics::kUgvActuation, strongest());
  std::this_thread::sleep_for(500ms);  // matched
  const double start_s = obs.sim_time_s();
  for (const auto& [what, m] : bad_uav_commands(start_s)) {
    inject(obs, uav, m, {"sim"}, "coop/sim/uav_velocity: " + what);
  }
  for (const auto& [what, m] : bad_ugv_commands(obs.sim_time_s(), 1)) {
    inject(obs, ugv, m, {"sim"}, "coop/sim/ugv_velocity: " + what);
  }
  for (int k = 0; k < 3; ++k) {
    inject(obs, ugv, ugv_velocity(obs.sim_time_s(), 99, 0.1, 0, 0.2), {"sim"},
           "coop/sim/ugv_velocity: unknown robot 99");
  }
  std::this_thread::sleep_for(300ms);  // a future-stamped command, had it been taken, moves now
  // Never applied: in ideal kinematics any accepted command moves a robot (or makes it NaN).
  EXPECT_EQ(motion_since(obs, start_s), 0.0);
  EXPECT_EQ(count_of(sim.stdout_text(), "unknown robot id 99"), 1u) << sim.stdout_text();

  // Nothing latched: valid commands sent now are applied.
  const auto ugv_before = ugv_at(obs, 1);
  const double before_s = obs.sim_time_s();
  send_valid(
      obs, uav, [](double t) { return uav_velocity(t, 0.2, 0, 0, 0, 0.2); }, 600ms);
  send_valid(
      obs, ugv, [](double t) { return ugv_velocity(t, 1, 0.1, 0, 0.2); }, 600ms);
  std::this_thread::sleep_for(100ms);
  EXPECT_GT(motion_since(obs, before_s), 0.05) << "the UAV did not follow a valid command";
  EXPECT_GT(ugv_at(obs, 1).first - ugv_before.first, 0.03) << "UGV 1 ignored a valid command";
  stop_all({&sim});
}

TEST(BadInput, SimulatorRefusesBadRotorAndWheelCommands) {
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string scenario = write_scenario("dynamic", kDynamic);
  Process sim(agent("sim/app/coop_sim", domain, {"--scenario", scenario, "--duration", "60"}));
  ASSERT_TRUE(
      eventually([&] { return obs.status("sim").has_value() && obs.sim_time_s() > 0.5; }, 15s))
      << sim.stdout_text() << sim.stderr_text();
  dds::Writer<RotorSpeedCommand> rotor(obs.participant(), dds::topics::kRotorCmd, strongest());
  dds::Writer<WheelSpeedCommand> wheel(obs.participant(), dds::topics::kWheelCmd, strongest());
  std::this_thread::sleep_for(500ms);
  const auto rotors = [](double t, double w0, double w1, double w2, double w3) {
    RotorSpeedCommand c;
    c.header().sim_time_s(t);
    c.rotor_speed_rad_s() = {w0, w1, w2, w3};
    return c;
  };
  const auto wheels = [](double t, std::uint32_t id, double left, double right) {
    WheelSpeedCommand c;
    c.header().sim_time_s(t);
    c.robot_id(id);
    c.left_rad_s(left);
    c.right_rad_s(right);
    return c;
  };
  const double start_s = obs.sim_time_s();
  const double t = start_s;
  const std::vector<std::pair<std::string, RotorSpeedCommand>> bad_rotors = {
      {"NaN", rotors(t, kNaN, 400, 400, 400)},
      {"+Inf", rotors(t, 400, kInf, 400, 400)},
      {"-Inf", rotors(t, 400, 400, -kInf, 400)},
      {"negative", rotors(t, 400, 400, 400, -10)},
      {"1e6 rad/s", rotors(t, 1e6, 1e6, 1e6, 1e6)},
      {"stamp NaN", rotors(kNaN, 400, 400, 400, 400)},
      {"stamped 1e6 s ahead", rotors(t + 1e6, 400, 400, 400, 400)},
  };
  for (const auto& [what, m] : bad_rotors) {
    inject(obs, rotor, m, {"sim"}, "coop/uav/rotor_cmd: " + what);
  }
  const std::vector<std::pair<std::string, WheelSpeedCommand>> bad_wheels = {
      {"NaN", wheels(t, 1, kNaN, 1)},       {"+Inf", wheels(t, 1, 1, kInf)},
      {"-Inf", wheels(t, 1, -kInf, 1)},     {"1e6 rad/s", wheels(t, 1, 1e6, 1e6)},
      {"stamp NaN", wheels(kNaN, 1, 5, 5)}, {"stamped 1e6 s ahead", wheels(t + 1e6, 1, 5, 5)},
  };
  for (const auto& [what, m] : bad_wheels) {
    inject(obs, wheel, m, {"sim"}, "coop/ugv/wheel_cmd: " + what);
  }
  for (int k = 0; k < 3; ++k) {
    inject(obs, wheel, wheels(obs.sim_time_s(), 99, 5, 5), {"sim"},
           "coop/ugv/wheel_cmd: unknown robot 99");
  }
  std::this_thread::sleep_for(300ms);
  // Never applied: the UAV holds on the simulator's fail-safe (no valid rotor command ever came),
  // its rotors never beyond their maximum; the UGVs never turned a wheel.
  const auto truths = obs.truths();
  double max_rotor = 0.0;
  double z_min = kInf;
  double z_max = -kInf;
  for (const GroundTruth& g : truths) {
    if (g.header().sim_time_s() < start_s) continue;
    for (double w : g.uav().rotor_speed_rad_s()) max_rotor = std::max(max_rotor, std::abs(w));
    z_min = std::min(z_min, g.uav().position_m().z());
    z_max = std::max(z_max, g.uav().position_m().z());
    for (const auto& u : g.ugvs()) {
      EXPECT_EQ(u.linear_speed_m_s(), 0.0) << "UGV " << u.robot_id();
      EXPECT_EQ(u.angular_speed_rad_s(), 0.0) << "UGV " << u.robot_id();
    }
  }
  EXPECT_LE(max_rotor, 838.0);
  EXPECT_GT(z_min, 1.3);
  EXPECT_LT(z_max, 1.7);
  EXPECT_EQ(count_of(sim.stdout_text(), "unknown robot id 99"), 1u) << sim.stdout_text();

  // Nothing latched: valid commands are applied (the rotors spin down to the commanded speed,
  // UGV 1 drives).
  const auto ugv_before = ugv_at(obs, 1);
  const double control_s = obs.sim_time_s();
  std::thread rotor_thread([&] {
    send_valid(
        obs, rotor, [&](double now) { return rotors(now, 300, 300, 300, 300); }, 400ms);
  });
  send_valid(
      obs, wheel, [&](double now) { return wheels(now, 1, 10, 10); }, 400ms);
  rotor_thread.join();
  double min_rotor = kInf;
  for (const GroundTruth& g : obs.truths()) {
    if (g.header().sim_time_s() < control_s) continue;
    for (double w : g.uav().rotor_speed_rad_s()) min_rotor = std::min(min_rotor, w);
  }
  EXPECT_LT(min_rotor, 320.0) << "the simulator did not apply a valid rotor command";
  EXPECT_GT(ugv_at(obs, 1).first - ugv_before.first, 0.02) << "UGV 1 ignored a valid wheel command";
  stop_all({&sim});
}

TEST(BadInput, RobotAgentsRefuseBadVelocityCommands) {
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string scenario = write_scenario("agents", kIdeal);
  Process sim(agent("sim/app/coop_sim", domain, {"--scenario", scenario, "--duration", "60"}));
  Process uav(agent("agents/uav/coop_uav", domain, {"--ideal-kinematics"}));
  Process ugv(
      agent("agents/ugv/coop_ugv", domain,
            {"--id", "1", "--x", "0.5", "--y", "0", "--ideal-kinematics", "--log-level", "debug"}));
  ASSERT_TRUE(eventually(
      [&] {
        const auto u = obs.status("uav");
        const auto g = obs.status("ugv_1");
        return u && g && u->state() == AGENT_SAFE && g->state() == AGENT_SAFE;
      },
      15s))
      << uav.stdout_text() << ugv.stdout_text() << sim.stdout_text();
  dds::Writer<UavVelocityCommand> uav_cmd(obs.participant(), dds::topics::kUavVelocityCmd,
                                          strongest());
  dds::Writer<UgvVelocityCommand> ugv_cmd(obs.participant(), dds::topics::kUgvVelocityCmd,
                                          strongest());
  std::this_thread::sleep_for(500ms);
  const double start_s = obs.sim_time_s();
  for (const auto& [what, m] : bad_uav_commands(start_s)) {
    inject(obs, uav_cmd, m, {"uav"}, "coop/uav/velocity_cmd: " + what);
  }
  for (const auto& [what, m] : bad_ugv_commands(obs.sim_time_s(), 1)) {
    inject(obs, ugv_cmd, m, {"ugv_1"}, "coop/ugv/velocity_cmd: " + what);
  }
  // Robot ids that are not UGV 1's (2 exists, 99 does not): the UGV agent cannot tell them apart
  // (only the controller and the simulator know the team), so they are ignored, not refusals.
  const std::uint64_t ugv_rejected = obs.rejected("ugv_1");
  for (int k = 0; k < 3; ++k) {
    for (std::uint32_t id : {2u, 99u}) {
      UgvVelocityCommand m = ugv_velocity(obs.sim_time_s(), id, 0.1, 0, 0.2);
      ugv_cmd.write(m);
    }
    std::this_thread::sleep_for(50ms);
  }
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(obs.rejected("ugv_1"), ugv_rejected);
  EXPECT_EQ(obs.rejected("sim"), 0u) << "the agents forwarded nothing the simulator refuses";
  EXPECT_EQ(motion_since(obs, start_s), 0.0) << "a refused or foreign command was applied";
  // At most one line about robot 99 (none if the reader filters other robots' samples out).
  EXPECT_LE(count_of(ugv.stdout_text(), "samples of robot 99 are not for robot 1"), 1u)
      << ugv.stdout_text();

  const auto ugv_before = ugv_at(obs, 1);
  const double before_s = obs.sim_time_s();
  send_valid(
      obs, uav_cmd, [](double now) { return uav_velocity(now, 0.2, 0, 0, 0, 0.2); }, 600ms);
  send_valid(
      obs, ugv_cmd, [](double now) { return ugv_velocity(now, 1, 0.1, 0, 0.2); }, 600ms);
  std::this_thread::sleep_for(100ms);
  EXPECT_GT(motion_since(obs, before_s), 0.05) << "the UAV agent ignored a valid command";
  EXPECT_GT(ugv_at(obs, 1).first - ugv_before.first, 0.03) << "UGV 1 ignored a valid command";
  stop_all({&uav, &ugv, &sim});
}

/// What coop_controller and coop_weighting read, at 100 Hz: the clock, estimates of 4 UGVs seen
/// from a UAV hovering at 1.5 m, and their (zero) v_oa. Constant inputs: constant outputs.
class StubTeam {
 public:
  explicit StubTeam(dds::Participant& p)
      : clock_(p, dds::topics::kSimClock),
        estimates_(p, dds::topics::kEstimates),
        oa_(p, dds::topics::kObstacleAvoidance),
        thread_([this] { loop(); }) {}
  ~StubTeam() {
    stop_ = true;
    thread_.join();
  }
  double sim_time_s() const { return t_.load(); }
  static RelativeEstimates estimate(double t) {
    const double pts[4][2] = {{0.5, 0.1}, {-0.2, 0.5}, {-0.5, -0.2}, {0.1, -0.6}};
    RelativeEstimates e;
    e.header().sim_time_s(t);
    e.uav_attitude().w(1.0);
    e.uav_height_m(1.5);
    for (std::uint32_t i = 0; i < 4; ++i) {
      UgvEstimate u;
      u.robot_id(i + 1);
      u.position_c_m().x(pts[i][0]);
      u.position_c_m().y(-pts[i][1]);
      u.position_c_m().z(1.5);
      u.status(TRACK_TRACKING);
      e.ugvs().push_back(u);
    }
    return e;
  }

 private:
  void loop() {
    auto next = std::chrono::steady_clock::now();
    double t = 0.0;
    while (!stop_) {
      t += 0.01;
      t_.store(t);
      SimClock c;
      c.header().sim_time_s(t);
      c.tick_s(0.01);
      clock_.write(c);
      RelativeEstimates e = estimate(t);
      estimates_.write(e);
      for (std::uint32_t id = 1; id <= 4; ++id) {
        ObstacleAvoidance o;
        o.header().sim_time_s(t);
        o.robot_id(id);
        oa_.write(o);
      }
      next += 10ms;
      std::this_thread::sleep_until(next);
    }
  }

  dds::Writer<SimClock> clock_;
  dds::Writer<RelativeEstimates> estimates_;
  dds::Writer<ObstacleAvoidance> oa_;
  std::atomic<bool> stop_{false};
  std::atomic<double> t_{0.0};
  std::thread thread_;
};

using coop::testing::valid_mission;

TEST(BadInput, ControllerAndWeightingRefuseBadEstimatesTermsGainsAndMissions) {
  const int domain = unique_domain();
  Observer obs(domain);
  StubTeam team(obs.participant());
  dds::Writer<MissionSettings> mission(obs.participant(), dds::topics::kMission);
  {
    MissionSettings first = valid_mission(1);  // Scheme 2 adaptive (transient local: kept)
    mission.write(first);
  }
  Process controller(agent("agents/controller/coop_controller", domain, {"--ugv-ids", "1,2,3,4"}));
  Process weighting(agent("agents/weighting/coop_weighting", domain, {"--ugv-ids", "1,2,3,4"}));
  // Running: four UGVs in the task, Scheme 2 adaptive on the broadcast w_G = 1.
  ASSERT_TRUE(eventually(
      [&] {
        const auto tasks = obs.tasks();
        return !tasks.empty() && tasks.back().ugvs().size() == 4 &&
               tasks.back().code() == TASK_OK && tasks.back().scheme() == SCHEME_2_ADAPTIVE &&
               tasks.back().mission_revision() == 1 && obs.status("weighting").has_value() &&
               obs.status("controller").has_value();
      },
      15s))
      << controller.stdout_text() << weighting.stdout_text();
  std::this_thread::sleep_for(300ms);
  const TaskStatus baseline = obs.tasks().back();
  const std::size_t tasks_before = obs.tasks().size();
  const std::size_t gains_before = obs.gains().size();

  dds::Writer<RelativeEstimates> estimates(obs.participant(), dds::topics::kEstimates);
  dds::Writer<ObstacleAvoidance> oa(obs.participant(), dds::topics::kObstacleAvoidance);
  dds::Writer<WeightingGain> gain(obs.participant(), dds::topics::kWeightingGain);
  std::this_thread::sleep_for(500ms);

  const auto est = [&](const std::function<void(RelativeEstimates&)>& spoil) {
    RelativeEstimates e = StubTeam::estimate(team.sim_time_s());
    spoil(e);
    return e;
  };
  const std::vector<std::pair<std::string, RelativeEstimates>> bad_estimates = {
      {"attitude NaN", est([](RelativeEstimates& e) { e.uav_attitude().w(kNaN); })},
      {"attitude not a unit quaternion", est([](RelativeEstimates& e) { e.uav_attitude().w(2); })},
      {"omega +Inf", est([](RelativeEstimates& e) { e.uav_angular_velocity_rad_s().x(kInf); })},
      {"omega 1e3 rad/s", est([](RelativeEstimates& e) { e.uav_angular_velocity_rad_s().z(1e3); })},
      {"UGV 2 position NaN", est([](RelativeEstimates& e) { e.ugvs()[1].position_c_m().x(kNaN); })},
      {"UGV 3 position -Inf",
       est([](RelativeEstimates& e) { e.ugvs()[2].position_c_m().z(-kInf); })},
      {"UGV 4 position 1e6 m",
       est([](RelativeEstimates& e) { e.ugvs()[3].position_c_m().y(1e6); })},
      {"stamp NaN", est([](RelativeEstimates& e) { e.header().sim_time_s(kNaN); })},
      {"stamped 1e6 s ahead",
       est([](RelativeEstimates& e) { e.header().sim_time_s(e.header().sim_time_s() + 1e6); })},
  };
  for (const auto& [what, m] : bad_estimates) {
    inject(obs, estimates, m, {"controller"}, "coop/localizer/estimates: " + what);
  }
  for (int k = 0; k < 3; ++k) {
    inject(obs, estimates, est([](RelativeEstimates& e) {
             e.ugvs().resize(1);
             e.ugvs()[0].robot_id(99);
           }),
           {"controller"}, "coop/localizer/estimates: only unknown robot 99");
  }

  const auto term = [&](std::uint32_t id, double t, double vx, double vy) {
    ObstacleAvoidance o;
    o.header().sim_time_s(t);
    o.robot_id(id);
    o.v_oa_m_s().x(vx);
    o.v_oa_m_s().y(vy);
    o.norm_m_s(std::hypot(vx, vy));
    o.active(true);
    return o;
  };
  const std::vector<std::pair<std::string, ObstacleAvoidance>> bad_terms = {
      {"NaN", term(1, team.sim_time_s(), kNaN, 0)},
      {"+Inf", term(2, team.sim_time_s(), 0, kInf)},
      {"-Inf", term(3, team.sim_time_s(), -kInf, 0)},
      {"1e6 m/s", term(4, team.sim_time_s(), 1e6, 0)},
      {"stamp NaN", term(1, kNaN, 0.5, 0)},
      {"stamped 1e6 s ahead", term(1, team.sim_time_s() + 1e6, 0.5, 0)},
  };
  for (const auto& [what, m] : bad_terms) {
    inject(obs, oa, m, {"controller", "weighting"}, "coop/ugv/oa: " + what);
  }
  for (int k = 0; k < 3; ++k) {
    inject(obs, oa, term(99, team.sim_time_s(), 0.5, 0), {"controller", "weighting"},
           "coop/ugv/oa: unknown robot 99");
  }

  const auto gain_of = [&](double t, double w) {
    WeightingGain g;
    g.header().sim_time_s(t);
    g.w_g(w);
    g.k_oa_s_m(200);
    return g;
  };
  const std::vector<std::pair<std::string, WeightingGain>> bad_gains = {
      {"NaN", gain_of(team.sim_time_s(), kNaN)},
      {"+Inf", gain_of(team.sim_time_s(), kInf)},
      {"-Inf", gain_of(team.sim_time_s(), -kInf)},
      {"0.5 (< 1)", gain_of(team.sim_time_s(), 0.5)},
      {"1e12", gain_of(team.sim_time_s(), 1e12)},
      {"stamp NaN", gain_of(kNaN, 5)},
      {"stamped 1e6 s ahead", gain_of(team.sim_time_s() + 1e6, 5)},
  };
  for (const auto& [what, m] : bad_gains) {
    inject(obs, gain, m, {"controller"}, "coop/weighting/gain: " + what);
  }

  // Missions: refused whole by both (the weighting takes k_oa only from a mission the controller
  // accepts too), with high revisions that must not shut out the valid one that follows.
  std::uint32_t revision = 100;
  const auto bad_mission = [&](const std::function<void(MissionSettings&)>& spoil) {
    MissionSettings m = valid_mission(revision++);
    spoil(m);
    return m;
  };
  const std::vector<std::pair<std::string, MissionSettings>> bad_missions = {
      {"k_p NaN", bad_mission([](MissionSettings& m) { m.k_p().x(kNaN); })},
      {"gamma* +Inf", bad_mission([](MissionSettings& m) { m.gamma_star(kInf); })},
      {"k_s negative", bad_mission([](MissionSettings& m) { m.k_s(-1); })},
      {"k_p 1e300", bad_mission([](MissionSettings& m) { m.k_p().y(1e300); })},
      {"formation radius 1e9 m",
       bad_mission([](MissionSettings& m) { m.formation_radius_m(1e9); })},
      {"v_nav 1e6 m/s", bad_mission([](MissionSettings& m) { m.nav_velocity_m_s().x(1e6); })},
      {"unknown scheme", bad_mission([](MissionSettings& m) { m.scheme(static_cast<Scheme>(7)); })},
      {"k_oa -1", bad_mission([](MissionSettings& m) { m.k_oa_s_m(-1); })},
      {"k_oa 1e300", bad_mission([](MissionSettings& m) { m.k_oa_s_m(1e300); })},
  };
  for (const auto& [what, m] : bad_missions) {
    inject(obs, mission, m, {"controller", "weighting"}, "coop/mission: " + what);
  }
  std::this_thread::sleep_for(300ms);

  // Never applied: every task cycle meanwhile commanded what the baseline did, over the same four
  // UGVs, with the same gain and mission, stamped with the stub's clock; the gain stayed 1.
  const auto tasks = obs.tasks();
  ASSERT_GT(tasks.size(), tasks_before + 50);
  for (std::size_t i = tasks_before; i < tasks.size(); ++i) {
    const TaskStatus& s = tasks[i];
    SCOPED_TRACE("task status at " + std::to_string(s.header().sim_time_s()));
    ASSERT_EQ(s.ugvs().size(), 4u);
    EXPECT_EQ(s.code(), TASK_OK);
    EXPECT_EQ(s.flags() & 1u, 0u) << "safe command";
    EXPECT_EQ(s.mission_revision(), baseline.mission_revision());
    EXPECT_EQ(s.w_g(), baseline.w_g());
    EXPECT_NEAR(s.v_a_m_s().x(), baseline.v_a_m_s().x(), 1e-9);
    EXPECT_NEAR(s.v_a_m_s().y(), baseline.v_a_m_s().y(), 1e-9);
    EXPECT_NEAR(s.v_a_m_s().z(), baseline.v_a_m_s().z(), 1e-9);
    EXPECT_LT(s.header().sim_time_s(), team.sim_time_s() + 1.0);
  }
  const auto gains = obs.gains();
  ASSERT_GT(gains.size(), gains_before + 50);
  for (std::size_t i = gains_before; i < gains.size(); ++i) {
    EXPECT_EQ(gains[i].w_g(), 1.0) << "at " << gains[i].header().sim_time_s();
    EXPECT_EQ(gains[i].contributors(), 4u);
    EXPECT_EQ(gains[i].k_oa_s_m(), 200.0);
  }
  EXPECT_EQ(count_of(controller.stdout_text(), "ignoring robot id 99"), 1u)
      << controller.stdout_text();
  EXPECT_EQ(count_of(weighting.stdout_text(), "ignoring v_oa of robot id 99"), 1u)
      << weighting.stdout_text();

  // Nothing latched: a valid mission of a lower revision than the refused ones is applied by both.
  MissionSettings good = valid_mission(50);
  good.k_oa_s_m(100);
  mission.write(good);
  EXPECT_TRUE(eventually([&] { return obs.tasks().back().mission_revision() == 50u; }))
      << controller.stdout_text();
  EXPECT_TRUE(eventually([&] { return obs.gains().back().k_oa_s_m() == 100.0; }))
      << weighting.stdout_text();
  stop_all({&controller, &weighting});
}

TEST(BadInput, LocalizerRefusesBadOdometry) {
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string scenario = write_scenario("localizer", kIdeal);
  Process sim(agent("sim/app/coop_sim", domain, {"--scenario", scenario, "--duration", "60"}));
  Process ugv1(agent("agents/ugv/coop_ugv", domain,
                     {"--id", "1", "--x", "0.5", "--y", "0", "--ideal-kinematics"}));
  Process ugv2(
      agent("agents/ugv/coop_ugv", domain,
            {"--id", "2", "--x", "-0.5", "--y", "0.3", "--heading", "1.0", "--ideal-kinematics"}));
  Process localizer(
      agent("agents/localizer/coop_localizer", domain,
            {"--ugv-ids", "1,2", "--prior", "1:0.5:0:0,2:-0.5:0.3:1", "--uav-start", "0,0"}));
  const auto both_tracking = [](const RelativeEstimates& e) {
    int n = 0;
    for (const auto& u : e.ugvs()) n += u.status() == TRACK_TRACKING ? 1 : 0;
    return e.ugvs().size() == 2 && n == 2;
  };
  ASSERT_TRUE(eventually(
      [&] {
        const auto e = obs.estimates();
        const auto s = obs.status("localizer");
        return !e.empty() && both_tracking(e.back()) && s && s->state() == AGENT_RUNNING;
      },
      20s))
      << localizer.stdout_text();
  dds::Writer<Odometry> odometry(obs.participant(), dds::topics::kOdometry);
  std::this_thread::sleep_for(500ms);
  const std::size_t estimates_before = obs.estimates().size();
  const RelativeEstimates reference = obs.estimates().back();

  const auto odo = [&](std::uint32_t id, double t, double x, double y, double heading,
                       double linear) {
    Odometry o;
    o.header().sim_time_s(t);
    o.robot_id(id);
    o.x_m(x);
    o.y_m(y);
    o.heading_rad(heading);
    o.linear_m_s(linear);
    return o;
  };
  const double t = obs.sim_time_s();
  const std::vector<std::pair<std::string, Odometry>> bad = {
      {"x NaN", odo(1, t, kNaN, 0, 0, 0)},
      {"y +Inf", odo(1, t, 0, kInf, 0, 0)},
      {"heading -Inf", odo(1, t, 0, 0, -kInf, 0)},
      {"stamp NaN", odo(1, kNaN, 0, 0, 0, 0)},
      {"x 1e6 m", odo(1, t, 1e6, 0, 0, 0)},
      {"speed 1e3 m/s", odo(1, t, 0, 0, 0, 1e3)},
      {"negative stamp", odo(1, -5, 0, 0, 0, 0)},
      {"stamped 1e6 s ahead", odo(1, t + 1e6, 0, 0, 0, 0)},
  };
  for (const auto& [what, m] : bad) {
    inject(obs, odometry, m, {"localizer"}, "coop/ugv/odometry: " + what);
  }
  for (int k = 0; k < 3; ++k) {
    inject(obs, odometry, odo(99, obs.sim_time_s(), 0, 0, 0, 0), {"localizer"},
           "coop/ugv/odometry: unknown robot 99");
  }
  // Nothing latched: UGV 1's own odometry is still taken (a future stamp, had it been accepted,
  // would make each of its samples out of order: counted, and the input stale).
  const std::uint64_t rejected = obs.rejected("localizer");
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(obs.rejected("localizer"), rejected);
  EXPECT_EQ(obs.status("localizer")->state(), AGENT_RUNNING) << obs.status("localizer")->detail();

  // Never applied: every estimate meanwhile kept both UGVs tracked where they were.
  const auto estimates = obs.estimates();
  ASSERT_GT(estimates.size(), estimates_before + 30);
  for (std::size_t i = estimates_before; i < estimates.size(); ++i) {
    const RelativeEstimates& e = estimates[i];
    SCOPED_TRACE("estimate at " + std::to_string(e.header().sim_time_s()));
    ASSERT_TRUE(both_tracking(e));
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& p = e.ugvs()[k].position_c_m();
      const auto& q = reference.ugvs()[k].position_c_m();
      EXPECT_EQ(e.ugvs()[k].robot_id(), reference.ugvs()[k].robot_id());
      EXPECT_NEAR(p.x(), q.x(), 0.01);
      EXPECT_NEAR(p.y(), q.y(), 0.01);
      EXPECT_NEAR(p.z(), q.z(), 0.01);
    }
  }
  EXPECT_EQ(count_of(localizer.stdout_text(), "odometry 99 sample rejected"), 1u)
      << localizer.stdout_text();
  stop_all({&localizer, &ugv1, &ugv2, &sim});
}

}  // namespace
}  // namespace coop::testing
