// Process-level tests of coop_controller against a stub team run by the test itself (clock,
// estimates, obstacle-avoidance terms, weighting gain): hot-standby failover after kill -9,
// the scheme switch through the mission topic, the stale-gain fallback, and N - 1 operation.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clock.hpp"
#include "support/eventually.hpp"
#include "support/mission_msg.hpp"
#include "support/process.hpp"
#include "support/shm_stall.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string controller() { return bin("agents/controller/coop_controller"); }

/// Publishes, at 100 Hz, what the controller reads: clock, estimates of 4 UGVs seen from a UAV
/// hovering at 1.5 m, their (zero) v_oa, and the weighting gain (unless switched off).
class StubTeam {
 public:
  explicit StubTeam(int domain)
      : participant_(dds::ParticipantOptions{domain, "", "", "stub_team"}),
        clock_(participant_, dds::topics::kSimClock),
        estimates_(participant_, dds::topics::kEstimates),
        oa_(participant_, dds::topics::kObstacleAvoidance),
        gain_(participant_, dds::topics::kWeightingGain),
        mission_(participant_, dds::topics::kMission),
        commands_(participant_, dds::topics::kUgvVelocityCmd,
                  [this](const UgvVelocityCommand& c, const eprosima::fastdds::dds::SampleInfo&) {
                    std::lock_guard<std::mutex> lock(mutex_);
                    if (c.robot_id() == 1) {
                      arrivals_.push_back(
                          {c.header().sender().to_string(), std::chrono::steady_clock::now()});
                    }
                  }),
        status_(participant_, dds::topics::kTaskStatus,
                [this](const TaskStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mutex_);
                  last_status_ = s;
                  ++statuses_;
                }) {
    thread_ = std::thread([this] { loop(); });
  }
  ~StubTeam() {
    stop_ = true;
    thread_.join();
  }

  void set_gain_enabled(bool on) { gain_on_ = on; }
  void set_ugv4_alive(bool on) { ugv4_alive_ = on; }
  void publish_mission(Scheme scheme, std::uint32_t revision) {
    MissionSettings m = testing::valid_mission(revision, scheme);
    mission_.write(m);
  }
  struct Arrival {
    std::string sender;
    std::chrono::steady_clock::time_point at;
  };
  std::vector<Arrival> arrivals() {
    std::lock_guard<std::mutex> lock(mutex_);
    return arrivals_;
  }
  TaskStatus last_status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_;
  }
  std::uint64_t statuses() {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_;
  }
  /// Deadlines of coop/ugv/velocity_cmd this reader missed (on any robot's instance).
  std::uint64_t command_deadline_misses() const { return commands_.deadline_missed(); }

 private:
  void loop() {
    const double pts[4][2] = {{0.5, 0.1}, {-0.2, 0.5}, {-0.5, -0.2}, {0.1, -0.6}};
    double t = 0.0;
    auto next = std::chrono::steady_clock::now();
    while (!stop_) {
      t += 0.01;
      SimClock c;
      c.header().sim_time_s(t);
      c.tick_s(0.01);
      clock_.write(c);
      RelativeEstimates e;
      e.header().sim_time_s(t);
      e.uav_attitude().w(1.0);
      for (std::uint32_t i = 0; i < 4; ++i) {
        UgvEstimate u;
        u.robot_id(i + 1);
        u.position_c_m().x(pts[i][0]);
        u.position_c_m().y(-pts[i][1]);
        u.position_c_m().z(1.5);
        u.status(TRACK_TRACKING);
        e.ugvs().push_back(u);
        if (i < 3 || ugv4_alive_) {
          ObstacleAvoidance oa;
          oa.header().sim_time_s(t);
          oa.robot_id(i + 1);
          oa_.write(oa);
        }
      }
      estimates_.write(e);
      if (gain_on_) {
        WeightingGain g;
        g.header().sim_time_s(t);
        g.w_g(1.0);
        gain_.write(g);
      }
      next += 10ms;
      std::this_thread::sleep_until(next);
    }
  }

  // What the readers' callbacks write: declared before them, so destroyed after them (a command
  // still arriving while the stub team is destroyed must find it).
  std::mutex mutex_;
  std::vector<Arrival> arrivals_;
  TaskStatus last_status_;
  std::uint64_t statuses_ = 0;
  dds::Participant participant_;
  dds::Writer<SimClock> clock_;
  dds::Writer<RelativeEstimates> estimates_;
  dds::Writer<ObstacleAvoidance> oa_;
  dds::Writer<WeightingGain> gain_;
  dds::Writer<MissionSettings> mission_;
  dds::Reader<UgvVelocityCommand> commands_;
  dds::Reader<TaskStatus> status_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> gain_on_{true};
  std::atomic<bool> ugv4_alive_{true};
  std::thread thread_;
};

using coop::testing::eventually;

Process start_controller(int domain, const std::string& name, int strength) {
  return Process({controller(), "--domain", std::to_string(domain), "--name", name,
                  "--ownership-strength", std::to_string(strength), "--ugv-ids", "1,2,3,4"});
}

/// One failover: a primary and a standby controller over a fresh stub team; the primary is
/// killed -9 once it drives.
struct Failover {
  bool took_over = false;         ///< the standby's commands arrived within 5 s of the kill
  double takeover_ms = 0.0;       ///< last primary command to the first standby one
  double max_gap_ms = 0.0;        ///< largest gap between two commands from 1 s before the kill
  bool weaker_delivered = false;  ///< a standby command arrived while the primary drove
  /// The primary missed its command deadline while it drove (the machine was too loaded to
  /// keep 100 Hz): DDS then hands the instance to the standby, so a standby command is right.
  bool primary_missed_deadline = false;
  std::string output;      ///< both controllers' logs
  bool shm_stall = false;  ///< a process logged the Fast DDS shared-memory mutex stall
};

Failover kill_the_primary() {
  const ShmStallWatch watch;  // the stub team pushes into the killed primary's port too
  const int domain = unique_domain();
  StubTeam team(domain);
  team.publish_mission(SCHEME_2, 1);
  Process primary = start_controller(domain, "ctrl_primary", 20);
  Process standby = start_controller(domain, "ctrl_standby", 10);
  Failover f;
  // The strongest instance drives: the standby's commands never reach the reader.
  EXPECT_TRUE(eventually(
      [&] {
        const auto a = team.arrivals();
        return a.size() > 100 && a.back().sender == "ctrl_primary";
      },
      20s))
      << primary.stdout_text() << standby.stdout_text();
  const std::uint64_t misses = team.command_deadline_misses();
  std::this_thread::sleep_for(500ms);
  for (const auto& a : team.arrivals()) {
    if (a.at > std::chrono::steady_clock::now() - 300ms && a.sender != "ctrl_primary") {
      f.weaker_delivered = true;
    }
  }
  f.primary_missed_deadline = team.command_deadline_misses() != misses;
  const auto kill_at = std::chrono::steady_clock::now();
  primary.signal(SIGKILL);
  f.took_over = eventually(
      [&] {
        const auto a = team.arrivals();
        return !a.empty() && a.back().sender == "ctrl_standby";
      },
      5s);
  std::this_thread::sleep_for(500ms);
  const auto arrivals = team.arrivals();
  std::size_t last_primary = 0;
  for (std::size_t i = 0; i < arrivals.size(); ++i) {
    if (arrivals[i].sender == "ctrl_primary") last_primary = i;
  }
  // After the primary's last command, only the standby's.
  for (std::size_t i = last_primary + 1; i < arrivals.size(); ++i) {
    EXPECT_EQ(arrivals[i].sender, "ctrl_standby");
  }
  if (last_primary + 1 < arrivals.size()) {
    f.takeover_ms = std::chrono::duration<double, std::milli>(arrivals[last_primary + 1].at -
                                                              arrivals[last_primary].at)
                        .count();
  } else {
    f.took_over = false;
  }
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    if (arrivals[i - 1].at < kill_at - 1s) continue;
    f.max_gap_ms = std::max(
        f.max_gap_ms,
        std::chrono::duration<double, std::milli>(arrivals[i].at - arrivals[i - 1].at).count());
  }
  f.output = standby.stdout_text() + standby.stderr_text() + primary.stdout_text();
  f.shm_stall = dds::is_shm_mutex_stall(f.output) || watch.seen() > 0;
  return f;
}

TEST(ControllerProcess, StandbyTakesOverAfterKillNineWithinTheBound) {
  // Now and then the kill -9 lands while the primary holds a shared-memory port's mutex (about 1
  // run in 20 with the machine loaded): pushes into that port then wait 1 s (support/shm_stall).
  // That stall is Fast DDS's, not the failover's; so is a handover before the kill when the
  // loaded machine made the primary miss its command deadline. Such a run is repeated, at most
  // twice; any other miss fails at once.
  for (int attempt = 1;; ++attempt) {
    const Failover f = kill_the_primary();
    if (::testing::Test::HasFailure()) return;
    std::printf(
        "hot standby takeover gap: %.1f ms (largest gap between commands, from 1 s before the "
        "kill: %.1f ms)\n",
        f.takeover_ms, f.max_gap_ms);
    const bool within = f.took_over && f.takeover_ms < 100.0 && f.max_gap_ms < 200.0;
    if (!within && f.shm_stall && attempt < 3) {
      std::printf("attempt %d met the Fast DDS shared-memory mutex stall; again\n", attempt);
      continue;
    }
    if (f.weaker_delivered && f.primary_missed_deadline && attempt < 3) {
      std::printf("attempt %d: the primary missed its command deadline before the kill; again\n",
                  attempt);
      continue;
    }
    EXPECT_FALSE(f.weaker_delivered)
        << "the weaker writer must not be delivered"
        << (f.primary_missed_deadline ? " (the primary missed its deadline in every attempt)" : "");
    ASSERT_TRUE(f.took_over) << "the standby never took over\n" << f.output;
    EXPECT_GT(f.takeover_ms, 0.0);
    EXPECT_LT(f.takeover_ms, 100.0) << "target: under 100 ms with 100 Hz commands\n" << f.output;
    // The UGVs' command validity is 0.2 s: they never see a stale command.
    EXPECT_LT(f.max_gap_ms, 200.0);
    return;
  }
}

TEST(ControllerProcess, SchemeSwitchThroughTheMissionMovesEffortToTheUav) {
  const int domain = unique_domain();
  StubTeam team(domain);
  team.publish_mission(SCHEME_2, 1);
  Process c = start_controller(domain, "ctrl", 10);
  ASSERT_TRUE(eventually(
      [&] { return team.last_status().scheme() == SCHEME_2 && team.statuses() > 20; }, 20s))
      << c.stdout_text();
  const auto s2 = team.last_status();
  team.publish_mission(SCHEME_1, 2);
  ASSERT_TRUE(eventually([&] { return team.last_status().scheme() == SCHEME_1; }, 5s))
      << c.stdout_text();
  const auto s1 = team.last_status();
  auto norm = [](const Vector3& v) {
    return std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  };
  // Scheme 1: the UAV alone does the primary task (v_G,p = 0); Scheme 2 shares it.
  EXPECT_GT(norm(s1.v_a_p_m_s()), norm(s2.v_a_p_m_s()));
  for (const auto& u : s1.ugvs()) {
    EXPECT_LT(std::hypot(u.v_g_p_m_s().x(), u.v_g_p_m_s().y()), 1e-9);
  }
  double shared = 0.0;
  for (const auto& u : s2.ugvs()) {
    shared += std::hypot(u.v_g_p_m_s().x(), u.v_g_p_m_s().y());
  }
  EXPECT_GT(shared, 1e-4);
  EXPECT_NE(c.stdout_text().find("scheme switched"), std::string::npos);
}

TEST(ControllerProcess, StaleGainFallsBackAndNMinusOneKeepsTheTask) {
  const int domain = unique_domain();
  StubTeam team(domain);
  team.publish_mission(SCHEME_2_ADAPTIVE, 1);
  Process c = start_controller(domain, "ctrl", 10);
  ASSERT_TRUE(eventually(
      [&] { return team.statuses() > 20 && team.last_status().scheme() == SCHEME_2_ADAPTIVE; },
      20s))
      << c.stdout_text();
  EXPECT_EQ(team.last_status().flags() & kTaskFlagStaleGain, 0u);
  team.set_gain_enabled(false);
  ASSERT_TRUE(
      eventually([&] { return (team.last_status().flags() & kTaskFlagStaleGain) != 0; }, 5s));
  EXPECT_EQ(team.last_status().scheme(), SCHEME_1);
  EXPECT_NE(c.stdout_text().find("falling back to Scheme 1"), std::string::npos);
  team.set_ugv4_alive(false);
  ASSERT_TRUE(eventually([&] { return team.last_status().ugvs().size() == 3; }, 5s));
  EXPECT_EQ(team.last_status().code(), TASK_OK);
  EXPECT_NE(c.stdout_text().find("-> {1,2,3} (N = 3)"), std::string::npos) << c.stdout_text();
}

}  // namespace
}  // namespace coop::testing
