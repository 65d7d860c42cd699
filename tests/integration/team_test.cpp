// The whole team, launched by coopctl from a shipped scenario, observed by this test through
// coop/controller/status and coop/sim/ground_truth: the paper's simulation 2 in lockstep with
// ideal kinematics and sensors, and a lockstep run repeated for determinism.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "run_summary.pb.h"
#include "support/process.hpp"
#include "support/shm_stall.hpp"

#ifndef COOP_SOURCE_DIR
#error "COOP_SOURCE_DIR must be defined"
#endif

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

struct Sample {
  double t = 0.0;
  double e_p = 0.0;
  double e_s = 0.0;
  std::size_t active = 0;
  std::uint32_t flags = 0;
  double w_g = 0.0;
  double v_a = 0.0;
};

/// Watches a running team (reliable lockstep QoS variants, so little is missed).
class Observer {
 public:
  explicit Observer(int domain)
      : participant_(make(domain)),
        status_(*participant_, dds::topics::kTaskStatus,
                [this](const TaskStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
                  Sample x;
                  x.t = s.header().sim_time_s();
                  x.e_p = std::sqrt(s.e_p()[0] * s.e_p()[0] + s.e_p()[1] * s.e_p()[1] +
                                    s.e_p()[2] * s.e_p()[2]);
                  x.e_s = s.e_s_norm_m2();
                  x.active = s.ugvs().size();
                  x.flags = s.flags();
                  x.w_g = s.w_g();
                  x.v_a = std::sqrt(s.v_a_m_s().x() * s.v_a_m_s().x() +
                                    s.v_a_m_s().y() * s.v_a_m_s().y() +
                                    s.v_a_m_s().z() * s.v_a_m_s().z());
                  std::lock_guard<std::mutex> lock(mutex_);
                  samples_.push_back(x);
                }),
        truth_(*participant_, dds::topics::kGroundTruth,
               [this](const GroundTruth& g, const eprosima::fastdds::dds::SampleInfo&) {
                 std::lock_guard<std::mutex> lock(mutex_);
                 for (const auto& u : g.ugvs()) {
                   contact_ = contact_ || u.in_contact();
                   for (const auto& o : g.obstacles()) {
                     const double d = std::hypot(u.position_m().x() - o.center_m().x(),
                                                 u.position_m().y() - o.center_m().y()) -
                                      o.radius_m() - 0.065;
                     min_clearance_ = std::min(min_clearance_, d);
                   }
                 }
                 last_truth_t_ = g.header().sim_time_s();
               }) {}

  std::vector<Sample> samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  bool contact() {
    std::lock_guard<std::mutex> lock(mutex_);
    return contact_;
  }
  double min_clearance() {
    std::lock_guard<std::mutex> lock(mutex_);
    return min_clearance_;
  }

 private:
  static std::unique_ptr<dds::Participant> make(int domain) {
    auto p = std::make_unique<dds::Participant>(
        dds::ParticipantOptions{domain, "", "", "team_observer"});
    p->set_endpoint_profile_suffix("_lockstep");
    return p;
  }
  // What the callbacks write, declared before the readers so that it outlives them.
  std::mutex mutex_;
  std::vector<Sample> samples_;
  bool contact_ = false;
  double min_clearance_ = 1e9;
  double last_truth_t_ = 0.0;
  std::unique_ptr<dds::Participant> participant_;
  dds::Reader<TaskStatus> status_;
  dds::Reader<GroundTruth> truth_;
};

std::string scenario(const std::string& name) {
  return std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/" + name + ".txtpb";
}

TEST(Team, PaperSim2InLockstepReproducesThePaper) {
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string out = "/tmp/coop-team-sim2-" + std::to_string(getpid());
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_sim2"), "--domain",
               std::to_string(domain), "--out", out, "--time-mode", "lockstep"});
  const auto rc = ctl.wait(300s);
  ASSERT_TRUE(rc.has_value()) << "coopctl did not finish";
  EXPECT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();
  const auto s = obs.samples();
  ASSERT_GT(s.size(), 500u) << ctl.stdout_text();
  // The first cycles are safe holds until the localizer has confirmed every identity.
  const auto first =
      std::find_if(s.begin(), s.end(), [](const Sample& x) { return x.active == 4; });
  ASSERT_NE(first, s.end()) << "the task never ran over the 4 UGVs";
  EXPECT_LT(first->t, 2.0) << "identities confirmed within 2 s";
  const double e0 = first->e_p;
  EXPECT_NEAR(e0, 0.214, 0.01) << "control.md section 13: initial |e_p| of sim 2";
  // OA window: w_G > 1 only while some v_oa is non-zero.
  double oa_start = -1.0;
  double oa_end = -1.0;
  double max_ep_oa = 0.0;
  double max_es_oa = 0.0;
  for (const auto& x : s) {
    if (x.w_g > 1.0 + 1e-9) {
      if (oa_start < 0.0) oa_start = x.t;
      oa_end = x.t;
    }
  }
  ASSERT_GT(oa_start, 0.0) << "obstacle avoidance never activated";
  for (const auto& x : s) {
    if (x.t >= oa_start && x.t <= oa_end) {
      max_ep_oa = std::max(max_ep_oa, x.e_p);
      max_es_oa = std::max(max_es_oa, x.e_s);
    }
  }
  // Recovery: from when on does |e_s| stay below 1 % of its OA peak?
  double recovered_at = -1.0;
  for (const auto& x : s) {
    if (x.t <= oa_end) continue;
    if (x.e_s < 0.01 * max_es_oa) {
      if (recovered_at < 0.0) recovered_at = x.t;
    } else {
      recovered_at = -1.0;
    }
  }
  std::printf(
      "paper_sim2 (lockstep, ideal): |e_p| %.3g -> OA window %.2f..%.2f s, max |e_p| in "
      "window %.3g (%.2f %% of initial), max |e_s| in window %.3g, below 1 %% of it %.2f s after "
      "the window, min clearance %.3f m\n",
      e0, oa_start, oa_end, max_ep_oa, 100.0 * max_ep_oa / e0, max_es_oa, recovered_at - oa_end,
      obs.min_clearance());
  EXPECT_NEAR(oa_start, 13.1, 2.0);
  EXPECT_NEAR(oa_end, 30.3, 3.0);
  EXPECT_LT(max_ep_oa, 0.05 * e0) << "the compensation keeps e_p small during avoidance";
  EXPECT_GT(recovered_at, oa_end);
  EXPECT_LT(recovered_at - oa_end, 10.0);
  EXPECT_FALSE(obs.contact());
  EXPECT_GT(obs.min_clearance(), 0.0);
}

/// Runs paper_sim1 with the given scheme; returns (fitted log-slope of |e_p|, mean |v_A|), from
/// the run's report (`report/task.dat`, made from the recording: the recorder takes part in the
/// lockstep, so it has every cycle; a reader of the live run may match after the first cycles,
/// where |v_A| is largest).
std::pair<double, double> run_sim1(const std::string& scenario_name) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-team-" + scenario_name + "-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario(scenario_name), "--domain",
               std::to_string(domain), "--out", out});
  const auto rc = ctl.wait(300s);
  EXPECT_EQ(rc.value_or(-1), 0) << ctl.stdout_text() << ctl.stderr_text();
  std::ifstream task(out + "/report/task.dat");
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, speed = 0;
  std::size_t cycles = 0;
  for (std::string line; std::getline(task, line);) {
    if (line.empty() || line[0] == '#') continue;
    // t e_p_norm e_p0 e_p1 e_p2 e_s_norm w_g v_a_norm active ...
    std::istringstream row(line);
    double t = 0, e_p = 0, skip = 0, v_a = 0, active = 0;
    row >> t >> e_p >> skip >> skip >> skip >> skip >> skip >> v_a >> active;
    if (!row || active != 4) continue;
    ++cycles;
    speed += v_a;
    if (t > 1.0 && t < 8.0 && e_p > 0.0) {
      n += 1;
      sx += t;
      sy += std::log(e_p);
      sxx += t * t;
      sxy += t * std::log(e_p);
    }
  }
  EXPECT_GT(n, 100) << "too few task cycles in " << out << "/report/task.dat";
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return {slope, cycles > 0 ? speed / static_cast<double>(cycles) : 0.0};
}

TEST(Team, PaperSim1ErrorDecaysAtKpInBothSchemesAndSchemeOneCostsTheUavMore) {
  const auto [slope1, speed1] = run_sim1("paper_sim1");
  const auto [slope2, speed2] = run_sim1("paper_sim1_scheme2");
  std::printf(
      "paper_sim1: log-slope of |e_p| %.4f (Scheme 1), %.4f (Scheme 2); mean |v_A| %.4f "
      "/ %.4f m/s = %.2f\n",
      slope1, slope2, speed1, speed2, speed1 / speed2);
  EXPECT_NEAR(slope1, -1.0, 0.1) << "K_p = 1: within 10 %";
  EXPECT_NEAR(slope2, -1.0, 0.1);
  EXPECT_GT(speed1, speed2);
  EXPECT_NEAR(speed1 / speed2, 3.38, 0.3) << "control.md section 13";
}

/// The run's key figures, as `coopctl report` wrote them.
summary::RunSummary read_summary(const std::string& run_dir) {
  std::ifstream in(run_dir + "/report/summary.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  summary::RunSummary s;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &s).ok()) << json;
  return s;
}

// paper_gazebo (full quadrotor and differential-drive dynamics, noisy sensors, wind) in lockstep:
// the paper's Fig. 4 behaviour within the bounds stated in the README.
TEST(Team, PaperGazeboInLockstepKeepsThePrimaryTaskThroughTheAvoidance) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-team-gazebo-" + std::to_string(getpid());
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_gazebo"), "--domain",
               std::to_string(domain), "--out", out, "--time-mode", "lockstep"});
  const auto rc = ctl.wait(300s);
  ASSERT_TRUE(rc.has_value()) << "coopctl did not finish";
  ASSERT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();
  const summary::RunSummary s = read_summary(out);
  const double e0 = s.ep_norm_initial();
  std::printf(
      "paper_gazebo: |e_p| %.3g -> %.3g, OA %.2f-%.2f s, max |e_p| in OA %.3g, max |e_s| in OA "
      "%.3g, e_s recovery %.2f s, min clearance %.3f m\n",
      e0, s.ep_norm_final(), s.oa_windows(0).start_s(), s.oa_windows(0).end_s(),
      s.ep_norm_max_during_oa(), s.es_norm_max_during_oa(), s.es_recovery_time_s(),
      s.min_obstacle_clearance_m());
  EXPECT_NEAR(e0, 0.153, 0.01);
  EXPECT_LT(s.ep_norm_final(), 0.1 * e0) << "converged to the noise floor";
  ASSERT_GE(s.oa_windows_size(), 1);
  // One main avoidance window like the paper's (short flickers at its end may add others).
  const auto& w = s.oa_windows(0);
  EXPECT_NEAR(w.start_s(), 13.8, 3.0);
  EXPECT_GT(w.end_s() - w.start_s(), 8.0);
  EXPECT_LT(s.ep_norm_max_during_oa(), 0.15 * e0) << "compensation with noisy estimates";
  EXPECT_GT(s.es_norm_max_during_oa(), 10.0 * s.es_norm_final()) << "the formation bends";
  EXPECT_GE(s.es_recovery_time_s(), 0.0) << "and re-forms";
  EXPECT_LT(s.es_recovery_time_s(), 25.0);
  EXPECT_GT(s.min_obstacle_clearance_m(), 0.02) << "no contact with the obstacle";
  EXPECT_EQ(s.rejected_inputs(), 0u);
  EXPECT_EQ(s.scenario(), "paper_gazebo");
  EXPECT_EQ(s.seed(), 2u) << "the scenario's seed, carried through the recording's metadata";
}

// The whole team in lockstep, twice with one seed: every figure of the two runs is bit-identical
// (noisy sensors, wind, the localizer, the controller and the weighting gain included). 16 s of
// paper_gazebo reach the obstacle, so w_G, which is computed beside the controller at each tick,
// takes part.
TEST(Team, TwoLockstepRunsOfTheWholeTeamWithOneSeedAreBitIdentical) {
  std::vector<summary::RunSummary> runs;
  for (int i = 0; i < 2; ++i) {
    const std::string out =
        "/tmp/coop-team-twice-" + std::to_string(getpid()) + "-" + std::to_string(i);
    Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_gazebo"), "--domain",
                 std::to_string(unique_domain()), "--out", out, "--time-mode", "lockstep",
                 "--duration", "16"});
    const auto rc = ctl.wait(180s);
    ASSERT_TRUE(rc.has_value()) << "coopctl did not finish";
    ASSERT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();
    runs.push_back(read_summary(out));
  }
  const auto& a = runs[0];
  const auto& b = runs[1];
  ASSERT_GT(a.peak_w_g(), 1.0) << "the obstacle was reached: the weighting gain took part";
  EXPECT_EQ(a.ep_norm_initial(), b.ep_norm_initial());
  EXPECT_EQ(a.ep_norm_final(), b.ep_norm_final());
  EXPECT_EQ(a.es_norm_final(), b.es_norm_final());
  EXPECT_EQ(a.peak_w_g(), b.peak_w_g());
  EXPECT_EQ(a.min_ugv_distance_m(), b.min_ugv_distance_m());
  EXPECT_EQ(a.min_obstacle_clearance_m(), b.min_obstacle_clearance_m());
  EXPECT_EQ(a.mean_uav_speed_m_s(), b.mean_uav_speed_m_s());
}

/// The lines of an agent's log that tell what happened to the team: its active set, the
/// lockstep's members, warnings and errors.
std::string notable_lines(const std::string& path) {
  std::ifstream in(path);
  std::string line, kept = path + ":\n";
  while (std::getline(in, line)) {
    if (line.find("active set") != std::string::npos ||
        line.find("lockstep") != std::string::npos || line.find("[warning]") != std::string::npos ||
        line.find("[error]") != std::string::npos) {
      kept += line + "\n";
    }
  }
  return kept;
}

/// What one kill run came to.
enum class KillRun { kDone, kShmStall };

/// Who logged the Fast DDS shared-memory stall in a run: the files of its logs/ that hold it, or
/// "this test" (`watch`, the test process's own); empty if no one did.
std::string who_logged_the_stall(const std::string& run_dir, const ShmStallWatch& watch) {
  const std::string logs = logs_with_shm_stall(run_dir + "/logs");
  return !logs.empty() ? logs : watch.seen() > 0 ? "this test" : "";
}

/// One run of the test below. A wait that fails after the Fast DDS shared-memory stall
/// (support/shm_stall.hpp) returns kShmStall if `may_repeat`; any other miss is a failure.
KillRun kill_ugv_4_and_restart_it(bool may_repeat) {
  const ShmStallWatch watch;  // the observer's own port may be the stalled one
  const int domain = unique_domain();
  Observer obs(domain);
  const std::string out = "/tmp/coop-team-kill-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  // A long scenario that this test ends itself (SIGINT) once the restarted UGV is back, so the
  // kill, the drop and the rejoin all fall inside the run however fast the machine is. The
  // restart waits 4 s: longer than the simulator's 2 s StepDone timeout, so the lockstep goes on
  // without UGV 4 and the controller sees its v_oa go stale. (A replacement that acknowledges
  // ticks within those 2 s simply takes the dead process's place and nothing is dropped.)
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_sim1_scheme2"), "--domain",
               std::to_string(domain), "--out", out, "--duration", "600", "--restart-delay", "4"});
  const auto last = [&obs]() {
    const auto s = obs.samples();
    return s.empty() ? Sample{} : s.back();
  };
  const auto wait_for = [&](auto pred, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (pred(last())) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  };
  const auto stalled_in = [&] { return who_logged_the_stall(out, watch); };
  // A wait that failed: the stall explains it (the run is repeated), or the test fails.
  const auto missed = [&](const char* what) {
    const std::string stalled = stalled_in();
    if (may_repeat && !stalled.empty()) {
      std::printf("%s after the Fast DDS shared-memory mutex stall (logged by: %s); again\n", what,
                  stalled.c_str());
      ctl.signal(SIGINT);
      ctl.wait(60s);
      return KillRun::kShmStall;
    }
    ADD_FAILURE() << what << "\n"
                  << ctl.stdout_text() << notable_lines(out + "/logs/controller.log")
                  << notable_lines(out + "/logs/sim.log");
    return KillRun::kDone;
  };
  // Kill -9 UGV 4's agent once the task runs over the 4 UGVs.
  if (!wait_for([](const Sample& x) { return x.active == 4 && x.t > 4.0; }, 120s)) {
    return missed("the task never ran over 4 UGVs");
  }
  const double kill_t = last().t;
  const pid_t victim = find_agent("ugv_4", domain);
  if (victim <= 0) {
    ADD_FAILURE() << "no ugv_4 process";
    return KillRun::kDone;
  }
  if (::kill(victim, SIGKILL) != 0) {
    ADD_FAILURE() << "kill -9 of ugv_4 (pid " << victim << ") failed";
    return KillRun::kDone;
  }
  // The controller drops UGV 4 (its v_oa stopped); coopctl restarts the agent 4 s later; the
  // new process rejoins the lockstep and the controller takes it back.
  if (!wait_for([](const Sample& x) { return x.active == 3; }, 60s)) {
    return missed("UGV 4 never left the active set");
  }
  const double drop_t = last().t;
  if (!wait_for([](const Sample& x) { return x.active == 4; }, 60s)) {
    return missed("the restarted UGV 4 never rejoined");
  }
  const double rejoin_t = last().t;
  // Let the task settle again, then stop the run the way a user does.
  const bool settled =
      wait_for([&](const Sample& x) { return x.t > rejoin_t + 10.0 && x.e_p < 0.01; }, 90s);
  ctl.signal(SIGINT);
  const auto rc = ctl.wait(60s);
  if (!rc.has_value()) {
    ADD_FAILURE() << "coopctl did not stop on SIGINT";
    return KillRun::kDone;
  }
  EXPECT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();
  const Sample end = last();
  std::printf(
      "UGV 4 killed at t = %.2f s, dropped at %.2f s, back at %.2f s; |e_p| %.3g at t = %.2f s "
      "with %zu UGVs\n",
      kill_t, drop_t, rejoin_t, end.e_p, end.t, end.active);
  if (!settled && may_repeat && !stalled_in().empty()) {
    std::printf("|e_p| did not settle after the Fast DDS shared-memory mutex stall; again\n");
    return KillRun::kShmStall;
  }
  EXPECT_TRUE(settled) << "|e_p| did not settle below 0.01 after the rejoin";
  EXPECT_LT(drop_t - kill_t, 3.0);
  EXPECT_EQ(end.active, 4u);
  EXPECT_EQ(end.flags & 1u, 0u) << "no safe command at the end";
  // The simulator re-admitted the new process into the lockstep (not just its commands).
  std::ifstream sim_log(out + "/logs/sim.log");
  const std::string log((std::istreambuf_iterator<char>(sim_log)),
                        std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("lockstep: ugv_4 is back"), std::string::npos) << log;
  // The restarted process did not take over the killed one's participant id (and its ports).
  std::ifstream ugv_log(out + "/logs/ugv_4.log");
  const std::string ulog((std::istreambuf_iterator<char>(ugv_log)),
                         std::istreambuf_iterator<char>());
  std::vector<std::string> ids;
  for (std::size_t at = ulog.find("participant id "); at != std::string::npos;
       at = ulog.find("participant id ", at + 1)) {
    ids.push_back(ulog.substr(at + 15, ulog.find(',', at) - at - 15));
  }
  EXPECT_EQ(ids.size(), 2u) << ulog;
  if (ids.size() == 2) {
    EXPECT_NE(ids[0], ids[1]);
  }
  return KillRun::kDone;
}

TEST(Team, KilledUgvLeavesTheTeamAndItsRestartRejoinsTheLockstepAndTheTask) {
  // A kill -9 inside a shared-memory push or pop stalls pushes into that port for a second or
  // more, so that the lockstep crawls (README "Faults"). Such a run is repeated once.
  if (kill_ugv_4_and_restart_it(true) == KillRun::kShmStall) {
    kill_ugv_4_and_restart_it(false);
  }
}

/// The task status of a realtime team (realtime QoS: best effort, which a reliable lockstep
/// reader would not match), each sample stamped with its wall-clock arrival.
class RealtimeStatusWatch {
 public:
  struct Seen {
    std::chrono::steady_clock::time_point at;
    double t = 0.0;
    double e_p = 0.0;
    std::size_t active = 0;
    std::uint32_t flags = 0;
  };
  explicit RealtimeStatusWatch(int domain)
      : participant_(dds::ParticipantOptions{domain, "", "", "team_watch"}),
        status_(participant_, dds::topics::kTaskStatus,
                [this](const TaskStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
                  Seen x;
                  x.at = std::chrono::steady_clock::now();
                  x.t = s.header().sim_time_s();
                  x.e_p = std::sqrt(s.e_p()[0] * s.e_p()[0] + s.e_p()[1] * s.e_p()[1] +
                                    s.e_p()[2] * s.e_p()[2]);
                  x.active = s.ugvs().size();
                  x.flags = s.flags();
                  std::lock_guard<std::mutex> lock(mutex_);
                  seen_.push_back(x);
                }) {}
  std::vector<Seen> seen() {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }
  Seen last() {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_.empty() ? Seen{} : seen_.back();
  }
  /// Polls the latest sample until `pred(it)` holds; false after `timeout`.
  template <class Pred>
  bool wait_for(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (pred(last())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

 private:
  dds::Participant participant_;
  std::mutex mutex_;
  std::vector<Seen> seen_;
  dds::Reader<TaskStatus> status_;  // last: destroyed first, before what its callback uses
};

// A frozen (SIGSTOP) UGV agent stops writing coop/ugv/oa; the controller hears its writer's
// MANUAL_BY_TOPIC liveliness (QoS "presence", lease 250 ms) expire and drops it within the
// lease, instead of after the 0.5 s of sim time of the staleness rule (over 1 s in practice).
// Thawed (SIGCONT), it writes again and rejoins the task.
TEST(Team, FrozenUgvLeavesTheActiveSetWithinTheLivelinessLeaseAndRejoinsWhenThawed) {
  using Clock = std::chrono::steady_clock;
  const int domain = unique_domain();
  RealtimeStatusWatch obs(domain);
  const std::string out = "/tmp/coop-team-freeze-" + std::to_string(getpid());
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_sim1_scheme2"), "--domain",
               std::to_string(domain), "--out", out, "--time-mode", "realtime", "--duration",
               "120"});
  const auto wait_for = [&](auto pred, std::chrono::milliseconds timeout) {
    return obs.wait_for(pred, timeout);
  };
  // Freeze UGV 4's agent once the task has converged over the 4 UGVs.
  ASSERT_TRUE(wait_for(
      [](const RealtimeStatusWatch::Seen& x) { return x.active == 4 && x.t > 4.0 && x.e_p < 0.01; },
      120s))
      << ctl.stdout_text() << ctl.stderr_text();
  const pid_t victim = find_agent("ugv_4", domain);
  ASSERT_GT(victim, 0) << "no ugv_4 process";
  // Whatever happens below, never leave the agent stopped (coopctl could not stop it).
  struct Thaw {
    pid_t pid;
    ~Thaw() { ::kill(pid, SIGCONT); }
  } thaw{victim};
  const double stop_t = obs.last().t;
  const double stop_e_p = obs.last().e_p;
  const auto stopped_at = Clock::now();
  ASSERT_EQ(::kill(victim, SIGSTOP), 0);
  ASSERT_TRUE(wait_for([](const RealtimeStatusWatch::Seen& x) { return x.active == 3; }, 5s))
      << "UGV 4 never left the active set";
  // Held well below the participant lease (3 s), so only the writer's liveliness is at play.
  std::this_thread::sleep_for(1s);
  const auto held = obs.seen();
  const auto thawed_at = Clock::now();
  ASSERT_EQ(::kill(victim, SIGCONT), 0);
  ASSERT_TRUE(wait_for([](const RealtimeStatusWatch::Seen& x) { return x.active == 4; }, 30s))
      << "UGV 4 never rejoined";
  const auto rejoined_at = Clock::now();
  const double rejoin_t = obs.last().t;
  const bool settled = wait_for(
      [&](const RealtimeStatusWatch::Seen& x) {
        return x.active == 4 && x.t > rejoin_t + 1.0 && x.e_p < 0.01;
      },
      60s);
  const RealtimeStatusWatch::Seen end = obs.last();
  ctl.signal(SIGINT);
  const auto rc = ctl.wait(60s);
  ASSERT_TRUE(rc.has_value()) << "coopctl did not stop on SIGINT";
  EXPECT_EQ(*rc, 0) << ctl.stdout_text() << ctl.stderr_text();

  // Detection: the first status that left UGV 4 out, in wall time from the SIGSTOP.
  const auto dropped = std::find_if(
      held.begin(), held.end(), [&](const auto& x) { return x.at > stopped_at && x.active == 3; });
  ASSERT_NE(dropped, held.end());
  const double detect_s = std::chrono::duration<double>(dropped->at - stopped_at).count();
  std::size_t fewer = 0;
  for (auto it = dropped; it != held.end(); ++it) {
    if (it->active != 3) ++fewer;
  }
  double peak_e_p = 0.0;  // the disturbance of the drop and the rejoin
  for (const auto& x : obs.seen()) {
    if (x.at > stopped_at && x.t <= end.t) peak_e_p = std::max(peak_e_p, x.e_p);
  }
  std::printf(
      "UGV 4 frozen (SIGSTOP) at t = %.2f s: out of the active set after %.0f ms of wall time "
      "(t = %.2f s, %.2f s of sim time); thawed after %.2f s, back in %.0f ms (t = %.2f s); "
      "|e_p| %.3g at the freeze, peak %.3g, %.3g at t = %.2f s with %zu UGVs\n",
      stop_t, 1e3 * detect_s, dropped->t, dropped->t - stop_t,
      std::chrono::duration<double>(thawed_at - stopped_at).count(),
      1e3 * std::chrono::duration<double>(rejoined_at - thawed_at).count(), rejoin_t, stop_e_p,
      peak_e_p, end.e_p, end.t, end.active);
  EXPECT_LT(detect_s, 0.6) << "within the 250 ms lease plus a few cycles, not the sim-time rule";
  EXPECT_EQ(fewer, 0u) << "while frozen, exactly UGVs 1-3 stay active";
  EXPECT_TRUE(settled) << "|e_p| did not reconverge below 0.01 after the rejoin (" << end.e_p
                       << ")";
  EXPECT_EQ(end.flags & 1u, 0u) << "no safe command at the end";
  std::ifstream log_file(out + "/logs/controller.log");
  const std::string log((std::istreambuf_iterator<char>(log_file)),
                        std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("-> {1,2,3} (N = 3); UGV 4: liveliness lost (lease 250 ms)"),
            std::string::npos)
      << log;
}

// The localizer dies: every robot is held safe (the controller's estimate goes stale), and the
// team resumes on its own once coopctl has restarted it. Then the simulator dies: coopctl
// stops the team and says why, the recording stays readable, no process is left behind.
/// One run of the test below: kill -9 the localizer, then the simulator. A hold or resumption
/// that misses its bound after the Fast DDS shared-memory stall (support/shm_stall.hpp) returns
/// kShmStall if `may_repeat`; any other miss is a failure.
KillRun lose_the_localizer_then_the_simulator(bool may_repeat) {
  using Clock = std::chrono::steady_clock;
  const ShmStallWatch watch;  // the observer's own port may be the stalled one
  const int domain = unique_domain();
  RealtimeStatusWatch obs(domain);
  const std::string out = "/tmp/coop-team-loc-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_sim1_scheme2"), "--domain",
               std::to_string(domain), "--out", out, "--time-mode", "realtime", "--duration", "120",
               "--restart-delay", "1"});
  const auto wait_for = [&](auto pred, std::chrono::milliseconds timeout) {
    return obs.wait_for(pred, timeout);
  };
  // A bound missed after the stall: the run is stopped and repeated; else false (judge it).
  const auto repeat_after_stall = [&](const char* what) {
    const std::string stalled = who_logged_the_stall(out, watch);
    if (!may_repeat || stalled.empty()) return false;
    std::printf("%s after the Fast DDS shared-memory mutex stall (logged by: %s); again\n", what,
                stalled.c_str());
    ctl.signal(SIGINT);
    ctl.wait(60s);
    return true;
  };
  if (!wait_for(
          [](const RealtimeStatusWatch::Seen& x) {
            return x.active == 4 && x.t > 3.0 && x.e_p < 0.01;
          },
          120s)) {
    ADD_FAILURE() << "the task never ran over 4 UGVs\n" << ctl.stdout_text() << ctl.stderr_text();
    return KillRun::kDone;
  }
  const pid_t localizer = find_agent("localizer", domain);
  if (localizer <= 0) {
    ADD_FAILURE() << "no localizer process";
    return KillRun::kDone;
  }
  const auto killed_at = Clock::now();
  if (::kill(localizer, SIGKILL) != 0) {
    ADD_FAILURE() << "kill -9 of the localizer (pid " << localizer << ") failed";
    return KillRun::kDone;
  }
  const bool held =
      wait_for([](const RealtimeStatusWatch::Seen& x) { return (x.flags & 1u) != 0; }, 5s);
  const double hold_s = std::chrono::duration<double>(Clock::now() - killed_at).count();
  if ((!held || hold_s >= 1.0) && repeat_after_stall("the safe hold came late")) {
    return KillRun::kShmStall;
  }
  if (!held) {
    ADD_FAILURE() << "no safe hold after the localizer died";
    return KillRun::kDone;
  }
  const bool resumed = wait_for(
      [](const RealtimeStatusWatch::Seen& x) {
        return (x.flags & 1u) == 0 && x.active == 4 && x.e_p < 0.01;
      },
      30s);
  if (!resumed && repeat_after_stall("the team did not resume")) {
    return KillRun::kShmStall;
  }
  if (!resumed) {
    ADD_FAILURE() << "the team did not resume after the localizer's restart";
    return KillRun::kDone;
  }
  const double resume_s = std::chrono::duration<double>(Clock::now() - killed_at).count();
  std::printf("localizer killed: safe hold after %.0f ms, resumed (|e_p| < 0.01) after %.2f s\n",
              1e3 * hold_s, resume_s);
  EXPECT_LT(hold_s, 1.0) << "the 0.2 s estimate timeout plus a cycle";

  const pid_t sim = find_agent("sim", domain);
  if (sim <= 0 || ::kill(sim, SIGKILL) != 0) {
    ADD_FAILURE() << "no simulator to kill -9 (pid " << sim << ")";
    return KillRun::kDone;
  }
  const auto rc = ctl.wait(30s);
  if (!rc.has_value()) {
    ADD_FAILURE() << "coopctl did not end the run";
    return KillRun::kDone;
  }
  EXPECT_EQ(*rc, 1);
  EXPECT_NE(ctl.stderr_text().find("the simulator failed"), std::string::npos) << ctl.stderr_text();
  EXPECT_TRUE(team_processes(domain).empty()) << "processes left behind";
  EXPECT_TRUE(std::filesystem::exists(out + "/report/summary.json")) << ctl.stdout_text();
  return KillRun::kDone;
}

TEST(Team, LocalizerLossHoldsTheTeamSafeUntilItIsBackAndASimulatorLossEndsTheRunCleanly) {
  // As the killed-UGV test: a run that meets the shared-memory stall is repeated once.
  if (lose_the_localizer_then_the_simulator(true) == KillRun::kShmStall) {
    lose_the_localizer_then_the_simulator(false);
  }
}

// coopctl killed with -9: every process of its team exits on its own (parent-death signal).
TEST(Team, KillingCoopctlLeavesNoOrphans) {
  const int domain = unique_domain();
  RealtimeStatusWatch obs(domain);
  const std::string out = "/tmp/coop-team-orphans-" + std::to_string(getpid());
  Process ctl({bin("agents/coopctl/coopctl"), "launch", scenario("paper_sim1_scheme2"), "--domain",
               std::to_string(domain), "--out", out, "--time-mode", "realtime", "--duration",
               "120"});
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline && obs.last().active != 4) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(obs.last().active, 4u) << ctl.stdout_text() << ctl.stderr_text();
  ASSERT_EQ(team_processes(domain).size(), 11u) << "recorder, mission, localizer, controller, "
                                                   "weighting, uav, 4 UGVs, sim";
  ctl.signal(SIGKILL);
  ASSERT_TRUE(ctl.wait(10s).has_value());
  const auto gone_by = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < gone_by && !team_processes(domain).empty()) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(team_processes(domain).empty()) << "orphans left";
}

}  // namespace
}  // namespace coop::testing
