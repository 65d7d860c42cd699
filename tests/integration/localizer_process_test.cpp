// Process-level tests of coop_localizer (label process): the synthetic scenario of the unit
// tests (tests/unit/localizer/scenario.hpp) is published over DDS in real time; the estimates
// must follow every camera frame, carry its origin, and identify the UGVs; a stale IMU and an
// unknown robot id must show on coop/status.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clock.hpp"
#include "scenario.hpp"
#include "support/eventually.hpp"
#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;
using localizer::test::FrameTruth;
using localizer::test::ScenarioConfig;

std::string localizer_bin() { return bin("agents/localizer/coop_localizer"); }

using coop::testing::eventually;

coop::Vector3 vec(const Eigen::Vector3d& v) {
  coop::Vector3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}

/// Publishes the scenario's samples on the sensor topics, paced to the wall clock.
class DdsFeed : public localizer::test::SensorSink {
 public:
  explicit DdsFeed(dds::Participant& p)
      : imu_(p, dds::topics::kImu),
        altimeter_(p, dds::topics::kAltimeter),
        velocity_(p, dds::topics::kVelocitySensor),
        odometry_(p, dds::topics::kOdometry),
        camera_(p, dds::topics::kCamera),
        start_(std::chrono::steady_clock::now()) {}

  bool matched() const {
    return imu_.matched() > 0 && altimeter_.matched() > 0 && velocity_.matched() > 0 &&
           odometry_.matched() > 0 && camera_.matched() > 0;
  }
  void restart_clock() { start_ = std::chrono::steady_clock::now(); }

  void attitude(const localizer::AttitudeSample& s) override {
    pace(s.time_s);
    coop::Imu m;
    m.header().sim_time_s(s.time_s);
    coop::Quaternion q;
    q.w(s.attitude.w());
    q.x(s.attitude.x());
    q.y(s.attitude.y());
    q.z(s.attitude.z());
    m.attitude(q);
    m.angular_velocity_rad_s(vec(s.angular_velocity_rad_s));
    imu_.write(m);
  }
  void altitude(const localizer::AltitudeSample& s) override {
    pace(s.time_s);
    coop::Altimeter m;
    m.header().sim_time_s(s.time_s);
    m.height_m(s.height_m);
    altimeter_.write(m);
  }
  void velocity(const localizer::VelocitySample& s) override {
    pace(s.time_s);
    coop::VelocitySensor m;
    m.header().sim_time_s(s.time_s);
    m.velocity_m_s(vec(s.velocity_m_s));
    velocity_.write(m);
  }
  void odometry(const localizer::OdometrySample& s) override {
    pace(s.time_s);
    write_odometry(s);
  }
  void camera(const localizer::CameraFrame& f, const FrameTruth& truth) override {
    pace(f.time_s);
    coop::CameraFeatures m;
    m.header().sim_time_s(f.time_s);
    m.fx_px(f.intrinsics.fx_px);
    m.fy_px(f.intrinsics.fy_px);
    m.cx_px(f.intrinsics.cx_px);
    m.cy_px(f.intrinsics.cy_px);
    m.width_px(static_cast<std::uint32_t>(f.intrinsics.width_px));
    m.height_px(static_cast<std::uint32_t>(f.intrinsics.height_px));
    for (const Eigen::Vector2d& p : f.points_px) {
      coop::ImagePoint ip;
      ip.u_px(p.x());
      ip.v_px(p.y());
      m.points().push_back(ip);
    }
    camera_.write(m);
    if (stranger_id != 0) {
      localizer::OdometrySample o;
      o.robot_id = stranger_id;
      o.time_s = f.time_s;
      write_odometry(o);
    }
    std::lock_guard<std::mutex> lock(mutex);
    frames[camera_.seq()] = truth;
  }
  void write_odometry(const localizer::OdometrySample& s) {
    coop::Odometry m = to_idl(s);
    odometry_.write(m);
  }

  std::uint32_t stranger_id = 0;  ///< if set, odometry of this robot follows every frame
  std::mutex mutex;
  std::map<std::uint64_t, FrameTruth> frames;  ///< camera header seq -> truth

 private:
  static coop::Odometry to_idl(const localizer::OdometrySample& s) {
    coop::Odometry m;
    m.header().sim_time_s(s.time_s);
    m.robot_id(s.robot_id);
    m.x_m(s.x_m);
    m.y_m(s.y_m);
    m.heading_rad(s.heading_rad);
    m.linear_m_s(s.linear_m_s);
    m.angular_rad_s(s.angular_rad_s);
    return m;
  }
  void pace(double t) {
    std::this_thread::sleep_until(start_ + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                               std::chrono::duration<double>(t)));
  }

  dds::Writer<coop::Imu> imu_;
  dds::Writer<coop::Altimeter> altimeter_;
  dds::Writer<coop::VelocitySensor> velocity_;
  dds::Writer<coop::Odometry> odometry_;
  dds::Writer<coop::CameraFeatures> camera_;
  std::chrono::steady_clock::time_point start_;
};

class LocalizerProcess : public ::testing::Test {
 protected:
  LocalizerProcess()
      : domain_(unique_domain()),
        participant_(dds::ParticipantOptions{domain_, "", "", "feed"}),
        proc_({localizer_bin(), "--domain", std::to_string(domain_), "--ugv-ids", "1,2,3,4",
               "--status-rate", "10", "--name", "loc_test"}),
        feed_(participant_),
        estimates_(
            participant_, dds::topics::kEstimates,
            [this](const coop::RelativeEstimates& e, const eprosima::fastdds::dds::SampleInfo&) {
              const std::int64_t now_ns = runtime::wall_time_ns();
              std::lock_guard<std::mutex> lock(mutex_);
              received_.push_back(e);
              latency_us_.push_back(
                  static_cast<double>(now_ns - e.header().origin().wall_time_ns()) * 1e-3);
            }),
        status_(participant_, dds::topics::kAgentStatus,
                [this](const coop::AgentStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
                  if (s.agent().to_string() == "loc_test") {
                    std::lock_guard<std::mutex> lock(mutex_);
                    statuses_.push_back(s);
                  }
                }) {}

  ~LocalizerProcess() override {
    if (proc_.running()) {
      proc_.signal(SIGTERM);
      proc_.wait(5s);
    }
  }

  void start() {
    ASSERT_TRUE(eventually([&] { return feed_.matched() && estimates_.matched() > 0; }, 15s))
        << proc_.stdout_text() << proc_.stderr_text();
    feed_.restart_clock();
  }

  int domain_;
  dds::Participant participant_;
  Process proc_;
  DdsFeed feed_;
  std::mutex mutex_;
  std::vector<coop::RelativeEstimates> received_;
  std::vector<coop::AgentStatus> statuses_;
  std::vector<double> latency_us_;  ///< camera frame publication -> estimate reception
  dds::Reader<coop::RelativeEstimates> estimates_;
  dds::Reader<coop::AgentStatus> status_;
};

TEST_F(LocalizerProcess, EstimatesFollowEveryFrameWithItsOriginAndTheRightIdentities) {
  start();
  ScenarioConfig sc = localizer::test::default_scenario(1);
  sc.duration_s = 8.0;
  localizer::test::Scenario(sc).run(feed_);
  std::this_thread::sleep_for(300ms);

  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t sent = feed_.frames.size();
  ASSERT_GT(sent, 200u);
  EXPECT_GE(received_.size(), sent * 95 / 100) << "estimates lost";
  int scored = 0;
  int identified = 0;
  for (const coop::RelativeEstimates& e : received_) {
    const auto it = feed_.frames.find(e.header().origin().seq());
    ASSERT_NE(it, feed_.frames.end()) << "origin is not a camera frame";
    EXPECT_EQ(e.header().origin().sender().to_string(), "feed");
    EXPECT_EQ(e.header().sim_time_s(), it->second.time_s);
    EXPECT_EQ(e.header().sender().to_string(), "loc_test");
    ASSERT_EQ(e.ugvs().size(), 4u);
    if (it->second.time_s < 2.5) {
      continue;
    }
    ++scored;
    bool all = true;
    for (std::size_t i = 0; i < 4; ++i) {
      const coop::UgvEstimate& u = e.ugvs()[i];
      EXPECT_EQ(u.robot_id(), i + 1);
      const Eigen::Vector3d p(u.position_c_m().x(), u.position_c_m().y(), u.position_c_m().z());
      const bool ok = (u.status() == coop::TRACK_TRACKING || u.status() == coop::TRACK_COASTING) &&
                      (p - it->second.position_c_m[i]).norm() < 0.1;
      all = all && ok;
    }
    identified += all ? 1 : 0;
  }
  EXPECT_GE(identified, scored * 97 / 100) << identified << " of " << scored;
  EXPECT_TRUE(proc_.running());
  std::sort(latency_us_.begin(), latency_us_.end());
  ASSERT_FALSE(latency_us_.empty());
  std::printf("camera -> estimates latency: p50 %.0f us, p99 %.0f us (%zu frames)\n",
              latency_us_[latency_us_.size() / 2], latency_us_[latency_us_.size() * 99 / 100],
              latency_us_.size());
  proc_.signal(SIGTERM);
  EXPECT_EQ(proc_.wait(2s).value_or(-1), 0) << proc_.stderr_text();
}

TEST_F(LocalizerProcess, StaleImuIsDegradedAndUnknownRobotsAreCounted) {
  start();
  ScenarioConfig sc = localizer::test::default_scenario(2);
  sc.duration_s = 4.0;
  sc.imu_enabled = [](double t) { return t < 1.5 || t > 3.0; };
  feed_.stranger_id = 9;
  localizer::test::Scenario(sc).run(feed_);
  std::this_thread::sleep_for(800ms);

  std::lock_guard<std::mutex> lock(mutex_);
  bool degraded_imu = false;
  bool running_after = false;
  std::uint64_t rejected = 0;
  std::uint64_t stale_events = 0;
  for (const coop::AgentStatus& s : statuses_) {
    if (s.state() == coop::AGENT_DEGRADED &&
        s.detail().to_string().find("imu") != std::string::npos) {
      degraded_imu = true;
    }
    if (degraded_imu && s.state() == coop::AGENT_RUNNING) {
      running_after = true;
    }
    rejected = std::max<std::uint64_t>(rejected, s.rejected_inputs());
    stale_events = std::max<std::uint64_t>(stale_events, s.stale_events());
  }
  EXPECT_TRUE(degraded_imu) << proc_.stdout_text();
  EXPECT_TRUE(running_after) << "back to running when the IMU returns";
  EXPECT_GE(rejected, 1u) << "odometry of robot 9";
  EXPECT_GE(stale_events, 1u);
  const std::string out = proc_.stdout_text();
  EXPECT_NE(out.find("odometry 9 sample rejected: unknown robot id"), std::string::npos) << out;
  EXPECT_NE(out.find("input imu is stale"), std::string::npos) << out;
}

TEST(LocalizerStartup, InvalidParameterIsRefusedNamingIt) {
  Process p({localizer_bin(), "--domain", std::to_string(unique_domain()), "--gate-chi2", "-1"});
  EXPECT_EQ(p.wait(10s).value_or(-1), 1);
  EXPECT_NE(p.stderr_text().find("gate_chi2"), std::string::npos) << p.stderr_text();
  Process q({localizer_bin(), "--domain", std::to_string(unique_domain()), "--ugv-ids", "1,x"});
  EXPECT_EQ(q.wait(10s).value_or(-1), 1);
  EXPECT_NE(q.stderr_text().find("--ugv-ids: 'x'"), std::string::npos) << q.stderr_text();
}

}  // namespace
}  // namespace coop::testing
