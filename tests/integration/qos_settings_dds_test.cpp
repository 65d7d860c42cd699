// In-process DDS tests (label dds) of the endpoint QoS settings (--qos / $COOP_QOS, the scenario's
// qos { }): applied over the XML profiles to the right endpoints only, accepted by Fast DDS, both
// ends with the same settings exchange samples, and ends with different settings are reported
// as a QoS mismatch.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/topics.hpp"
#include "coop/dds/writer.hpp"
#include "support/eventually.hpp"
#include "support/process.hpp"

namespace coop::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

using coop::testing::eventually;

double seconds(const eprosima::fastrtps::Duration_t& d) {
  return d == eprosima::fastrtps::c_TimeInfinite ? -1.0 : static_cast<double>(d.to_ns()) / 1e9;
}

std::unique_ptr<Participant> make(const std::string& name, const std::string& qos) {
  auto p =
      std::make_unique<Participant>(ParticipantOptions{testing::unique_domain(), "", "", name});
  p->set_qos_settings(runtime::parse_qos_settings(qos));
  return p;
}

TEST(QosSettingsDds, PeriodicStreamsAndLeasesChangeOtherProfilesDoNot) {
  const auto p_owner =
      make("qos_apply", "reliability=reliable,depth=8,deadline_scale=2,lease_ms=500");
  Participant& p = *p_owner;
  for (const TopicInfo* info :
       {&topics::kUgvVelocityCmd.info, &topics::kCamera.info, &topics::kObstacleAvoidance.info}) {
    SCOPED_TRACE(std::string(info->name));
    const auto w = detail::writer_qos(p, *info, {});
    const auto r = detail::reader_qos(p, *info, {});
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 8);
    EXPECT_EQ(r.history().depth, 8);
    EXPECT_GE(w.resource_limits().max_samples_per_instance, 8);
    EXPECT_GE(r.resource_limits().max_samples, 8 * r.resource_limits().max_instances);
  }
  // The table's 50 ms command deadline, doubled; no deadline where the table has none.
  EXPECT_DOUBLE_EQ(
      seconds(detail::writer_qos(p, topics::kUgvVelocityCmd.info, {}).deadline().period), 0.1);
  EXPECT_DOUBLE_EQ(
      seconds(detail::reader_qos(p, topics::kUgvVelocityCmd.info, {}).deadline().period), 0.1);
  EXPECT_EQ(seconds(detail::writer_qos(p, topics::kCamera.info, {}).deadline().period), -1.0);
  // The lease of presence; commands have none (their deadline hands ownership over), status
  // keeps its own 1.5 s.
  EXPECT_DOUBLE_EQ(
      seconds(detail::writer_qos(p, topics::kUgvVelocityCmd.info, {}).liveliness().lease_duration),
      -1.0);
  EXPECT_DOUBLE_EQ(
      seconds(
          detail::writer_qos(p, topics::kObstacleAvoidance.info, {}).liveliness().lease_duration),
      0.5);
  EXPECT_DOUBLE_EQ(
      seconds(
          detail::reader_qos(p, topics::kObstacleAvoidance.info, {}).liveliness().lease_duration),
      0.5);
  EXPECT_DOUBLE_EQ(
      seconds(detail::writer_qos(p, topics::kAgentStatus.info, {}).liveliness().lease_duration),
      1.5);
  // Settings and events keep their reliable transient-local profile.
  const auto mission = detail::writer_qos(p, topics::kMission.info, {});
  EXPECT_EQ(mission.history().depth, 1);
  EXPECT_EQ(mission.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(detail::writer_qos(p, topics::kTeamEvents.info, {}).history().depth, 32);
  // An explicit deadline option wins over the settings.
  WriterOptions o;
  o.deadline_s = 0.0;
  EXPECT_EQ(seconds(detail::writer_qos(p, topics::kUgvVelocityCmd.info, o).deadline().period),
            -1.0);
}

TEST(QosSettingsDds, ExplicitDeadlineBestEffortAndTheLockstepVariants) {
  const auto p_owner = make("qos_lockstep", "reliability=best_effort,deadline_ms=20,lease_ms=3000");
  Participant& p = *p_owner;
  p.set_endpoint_profile_suffix("_lockstep");
  const auto w = detail::writer_qos(p, topics::kUgvVelocityCmd.info, {});
  EXPECT_EQ(w.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(w.history().depth, 16) << "command_lockstep's depth, not changed";
  EXPECT_DOUBLE_EQ(seconds(w.deadline().period), 0.02);
  EXPECT_DOUBLE_EQ(seconds(w.liveliness().lease_duration), 3.0);
  EXPECT_EQ(seconds(detail::writer_qos(p, topics::kCamera.info, {}).deadline().period), -1.0);
}

// Every topic a lockstep tick carries is reliable and transient local in lockstep at both ends
// (a reader matched after a tick's sample was written still gets it: an agent announces itself
// before its readers are matched), and stays volatile in real time, where a late sample is
// worth nothing.
TEST(QosSettingsDds, EveryLockstepDataTopicIsReliableAndTransientLocalAndOnlyInLockstep) {
  const auto realtime_owner = make("qos_rt_durability", "");
  const auto lockstep_owner = make("qos_ls_durability", "");
  lockstep_owner->set_endpoint_profile_suffix("_lockstep");
  int checked = 0;
  for (const TopicInfo& info : all_topics()) {
    if (info.qos != "stream" && info.qos != "command" && info.qos != "actuator" &&
        info.qos != "presence") {
      continue;
    }
    SCOPED_TRACE(std::string(info.name));
    const auto w = detail::writer_qos(*lockstep_owner, info, {});
    const auto r = detail::reader_qos(*lockstep_owner, info, {});
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
    EXPECT_EQ(detail::writer_qos(*realtime_owner, info, {}).durability().kind,
              fdds::VOLATILE_DURABILITY_QOS);
    EXPECT_EQ(detail::reader_qos(*realtime_owner, info, {}).durability().kind,
              fdds::VOLATILE_DURABILITY_QOS);
    ++checked;
  }
  EXPECT_GE(checked, 15) << "the clock, the sensors, the commands, the estimates, the terms";
}

// What transient local does on the wire. A lockstep reader created after five samples were
// written, on a participant that existed before them (an agent that announced itself before its
// reader matched), still gets them when it matches. A reader that asks for no history (a live
// measuring tool) gets only what is written after it matched. A reader on a participant created
// after them (a process restarted into a running team) leaves them out: they are not news.
TEST(QosSettingsDds, ALateLockstepReaderGetsTheHistoryOfItsProcessLifetimeOnly) {
  const auto reader_owner = make("qos_tl_reader", "");
  reader_owner->set_endpoint_profile_suffix("_lockstep");
  const auto writer_owner = make("qos_tl_writer", "");
  writer_owner->set_endpoint_profile_suffix("_lockstep");
  Writer<GroundTruth> writer(*writer_owner, topics::kGroundTruth);
  GroundTruth g;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(writer.write(g));
  }
  const auto restarted_owner = make("qos_tl_restarted", "");
  restarted_owner->set_endpoint_profile_suffix("_lockstep");
  std::atomic<int> with_history{0};
  std::atomic<int> without_history{0};
  std::atomic<int> restarted{0};
  Reader<GroundTruth> late(*reader_owner, topics::kGroundTruth,
                           [&](const GroundTruth&, const fdds::SampleInfo&) { ++with_history; });
  ReaderOptions live = ReaderOptions::observer();
  live.late_history = false;
  EXPECT_EQ(detail::reader_qos(*reader_owner, topics::kGroundTruth.info, live).durability().kind,
            fdds::VOLATILE_DURABILITY_QOS);
  Reader<GroundTruth> tool(
      *reader_owner, topics::kGroundTruth,
      [&](const GroundTruth&, const fdds::SampleInfo&) { ++without_history; }, live);
  Reader<GroundTruth> after_restart(
      *restarted_owner, topics::kGroundTruth,
      [&](const GroundTruth&, const fdds::SampleInfo&) { ++restarted; });
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 3; }));
  ASSERT_TRUE(eventually([&] { return with_history.load() >= 5; })) << with_history.load();
  ASSERT_TRUE(eventually([&] { return after_restart.history_left_out() >= 5; }))
      << after_restart.history_left_out();
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(with_history.load(), 5);
  EXPECT_EQ(without_history.load(), 0) << "the history went to the reader that asked for none";
  EXPECT_EQ(restarted.load(), 0) << "samples from before the process were taken as news";
  EXPECT_EQ(late.history_left_out(), 0u);
  ASSERT_TRUE(writer.write(g));
  EXPECT_TRUE(eventually([&] {
    return without_history.load() == 1 && with_history.load() == 6 && restarted.load() == 1;
  })) << without_history.load()
      << " " << with_history.load() << " " << restarted.load();
  // Real time: volatile, and no cutoff either.
  const auto realtime_owner = make("qos_rt_cutoff", "");
  EXPECT_EQ(detail::history_cutoff_ns(*realtime_owner, topics::kGroundTruth.info, {}), 0);
  EXPECT_EQ(detail::history_cutoff_ns(*restarted_owner, topics::kMission.info, {}), 0)
      << "a state topic's history (the current mission) is kept";
}

// A process its supervisor restarted (COOP_REJOIN=1) reads lockstep periodic data volatile: the
// writers' history would reach it in one burst at its match, seconds old. It still takes the
// current mission from the state topic's history.
TEST(QosSettingsDds, ARestartedProcessReadsLockstepDataWithoutHistoryButKeepsTheMission) {
  ASSERT_EQ(setenv("COOP_REJOIN", "1", 1), 0);
  const auto rejoined = make("qos_rejoined", "");
  ASSERT_EQ(unsetenv("COOP_REJOIN"), 0);
  const auto fresh = make("qos_fresh", "");
  rejoined->set_endpoint_profile_suffix("_lockstep");
  fresh->set_endpoint_profile_suffix("_lockstep");
  EXPECT_TRUE(rejoined->rejoining());
  EXPECT_FALSE(fresh->rejoining());
  EXPECT_EQ(detail::reader_qos(*rejoined, topics::kGroundTruth.info, {}).durability().kind,
            fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(detail::reader_qos(*rejoined, topics::kUgvVelocityCmd.info, {}).durability().kind,
            fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(detail::reader_qos(*rejoined, topics::kMission.info, {}).durability().kind,
            fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(detail::reader_qos(*fresh, topics::kGroundTruth.info, {}).durability().kind,
            fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
}

TEST(QosSettingsDds, SameSettingsAtBothEndsExchangeSamples) {
  const auto a_owner = make("qos_same_a", "reliability=reliable,depth=8,lease_ms=500");
  Participant& a = *a_owner;
  const auto b_owner = make("qos_same_b", "reliability=reliable,depth=8,lease_ms=500");
  Participant& b = *b_owner;
  Reader<UgvVelocityCommand> reader(b, topics::kUgvVelocityCmd);
  Writer<UgvVelocityCommand> writer(a, topics::kUgvVelocityCmd);
  ASSERT_TRUE(eventually([&] { return writer.matched() >= 1; }));
  UgvVelocityCommand c;
  c.robot_id(3);
  std::vector<UgvVelocityCommand> got;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    ASSERT_TRUE(writer.write(c));
    eventually([&] { return reader.take(got) > 0; }, 100ms);
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front().robot_id(), 3u);
  EXPECT_EQ(writer.incompatible(), 0u);
}

/// Two writers of robot 2's wheel command in `writers`, one reader in `reader_p`, on the table's
/// profile or `profile`: how many of the two writers the reader hears in 100 rounds.
int writers_heard(Participant& writers, Participant& reader_p, const std::string& profile) {
  ReaderOptions ro;
  ro.qos_profile = profile;
  WriterOptions wo;
  wo.qos_profile = profile;
  Reader<WheelSpeedCommand> reader(reader_p, topics::kWheelCmd, {}, ro);
  Writer<WheelSpeedCommand> first(writers, topics::kWheelCmd, wo);
  Writer<WheelSpeedCommand> second(writers, topics::kWheelCmd, wo);
  EXPECT_TRUE(eventually([&] { return first.matched() >= 1 && second.matched() >= 1; }));
  WheelSpeedCommand c;
  c.robot_id(2);
  bool heard_first = false;
  bool heard_second = false;
  std::vector<WheelSpeedCommand> got;
  // Keep-last 1 per robot: take after each write, so that one writer's sample does not replace
  // the other's in the reader's history.
  const auto write_and_take = [&](Writer<WheelSpeedCommand>& w, double left) {
    c.left_rad_s(left);
    EXPECT_TRUE(w.write(c));
    std::this_thread::sleep_for(5ms);
    got.clear();
    reader.take(got);
    for (const WheelSpeedCommand& m : got) {
      heard_first = heard_first || m.left_rad_s() == 1.0;
      heard_second = heard_second || m.left_rad_s() == 2.0;
    }
  };
  for (int i = 0; i < 100; ++i) {
    write_and_take(first, 1.0);
    write_and_take(second, 2.0);
  }
  return static_cast<int>(heard_first) + static_cast<int>(heard_second);
}

// The actuator commands (a robot agent's wheel and rotor speeds to the simulator) have one writer
// per robot: SHARED ownership and no deadline, whose timer every write would restart. A second
// writer of the same robot, as a restarted agent's while the killed one's is still matched, is
// heard at once. (Under EXCLUSIVE ownership with equal strengths only one writer of the
// instance was; the controller's commands keep it, and their deadline, for the standby.)
TEST(QosSettingsDds, ActuatorCommandsAreSharedWithoutADeadline) {
  const auto p_owner = make("qos_actuator", "");
  Participant& p = *p_owner;
  for (const TopicInfo* info : {&topics::kWheelCmd.info, &topics::kRotorCmd.info,
                                &topics::kUavActuation.info, &topics::kUgvActuation.info}) {
    SCOPED_TRACE(std::string(info->name));
    EXPECT_EQ(std::string(info->qos), "actuator");
    for (const auto& q : {detail::writer_qos(p, *info, {}).ownership().kind,
                          detail::reader_qos(p, *info, {}).ownership().kind}) {
      EXPECT_EQ(q, fdds::SHARED_OWNERSHIP_QOS);
    }
    EXPECT_EQ(seconds(detail::writer_qos(p, *info, {}).deadline().period), -1.0);
    EXPECT_EQ(seconds(detail::reader_qos(p, *info, {}).deadline().period), -1.0);
  }
  EXPECT_EQ(detail::reader_qos(p, topics::kUgvVelocityCmd.info, {}).ownership().kind,
            fdds::EXCLUSIVE_OWNERSHIP_QOS);
  EXPECT_DOUBLE_EQ(
      seconds(detail::reader_qos(p, topics::kUgvVelocityCmd.info, {}).deadline().period), 0.05);

  const auto sim_owner = make("qos_actuator_sim", "");
  EXPECT_EQ(writers_heard(p, *sim_owner, ""), 2);
  // The control: the same exchange on the controller's `command` profile hears one writer.
  EXPECT_EQ(writers_heard(p, *sim_owner, "command"), 1);
}

// A reader made with watch_liveliness = false (the recorder's, the tools', the weighting gain's
// v_oa) requests no lease: it hears a writer whose lease a watching reader refuses, and Fast DDS
// tracks no liveliness for it (no alive writer counted), while a watching reader next to it
// sees the writer alive.
TEST(QosSettingsDds, AReaderWithoutLivelinessHearsAnyLeaseAndTracksNone) {
  const auto r_owner = make("qos_observer_r", "");
  Participant& r = *r_owner;
  ReaderOptions observer;
  observer.watch_liveliness = false;
  const auto q = detail::reader_qos(r, topics::kObstacleAvoidance.info, observer);
  EXPECT_EQ(q.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(seconds(q.liveliness().lease_duration), -1.0);
  EXPECT_EQ(
      seconds(detail::reader_qos(r, topics::kObstacleAvoidance.info, ReaderOptions::observer())
                  .liveliness()
                  .lease_duration),
      -1.0);
  EXPECT_EQ(
      seconds(detail::reader_qos(r, topics::kObstacleAvoidance.info, ReaderOptions::observer())
                  .deadline()
                  .period),
      -1.0);

  Reader<ObstacleAvoidance> passive(r, topics::kObstacleAvoidance, {}, observer);
  Reader<ObstacleAvoidance> watching(r, topics::kObstacleAvoidance);
  EXPECT_THROW(passive.on_liveliness([](const LivelinessEvent&) {}), std::logic_error);
  EXPECT_NO_THROW(watching.on_liveliness([](const LivelinessEvent&) {}));
  {
    // The table's 250 ms lease: both readers match; only the watching one counts it alive.
    const auto w_owner = make("qos_observer_w", "");
    Writer<ObstacleAvoidance> writer(*w_owner, topics::kObstacleAvoidance);
    ASSERT_TRUE(eventually([&] { return writer.matched() >= 2; }));
    ObstacleAvoidance oa;
    oa.robot_id(4);
    std::vector<ObstacleAvoidance> got;
    for (int i = 0; i < 50 && (got.empty() || watching.alive_writers() < 1); ++i) {
      ASSERT_TRUE(writer.write(oa));
      eventually([&] { return passive.take(got) > 0; }, 100ms);
    }
    ASSERT_FALSE(got.empty());
    EXPECT_EQ(got.front().robot_id(), 4u);
    EXPECT_EQ(watching.alive_writers(), 1);
    EXPECT_EQ(passive.alive_writers(), 0);
  }
  {
    // A 500 ms lease: the watching reader (250 ms) refuses it, the passive one hears it.
    const auto w_owner = make("qos_observer_w500", "lease_ms=500");
    Writer<ObstacleAvoidance> writer(*w_owner, topics::kObstacleAvoidance);
    ASSERT_TRUE(eventually([&] { return writer.matched() >= 1 && writer.incompatible() >= 1; }));
    EXPECT_EQ(writer.matched(), 1);
    ObstacleAvoidance oa;
    oa.robot_id(5);
    std::vector<ObstacleAvoidance> got;
    const auto heard = [&] {
      return std::any_of(got.begin(), got.end(),
                         [](const ObstacleAvoidance& m) { return m.robot_id() == 5u; });
    };
    for (int i = 0; i < 50 && !heard(); ++i) {
      ASSERT_TRUE(writer.write(oa));
      eventually([&] { return passive.take(got) > 0; }, 100ms);
    }
    EXPECT_TRUE(heard());
  }
}

TEST(QosSettingsDds, ReliableWriterServesABestEffortReader) {
  const auto a_owner = make("qos_rel_w", "reliability=reliable");
  Participant& a = *a_owner;
  const auto b_owner = make("qos_be_r", "");
  Participant& b = *b_owner;
  Reader<Altimeter> reader(b, topics::kAltimeter);
  Writer<Altimeter> writer(a, topics::kAltimeter);
  EXPECT_TRUE(eventually([&] { return writer.matched() >= 1; }));
  EXPECT_EQ(writer.incompatible(), 0u);
}

TEST(QosSettingsDds, DifferentSettingsAreAMismatchNotSilence) {
  {
    // A writer offering a 500 ms lease cannot serve a reader that requires 250 ms.
    const auto a_owner = make("qos_lease_w", "lease_ms=500");
    Participant& a = *a_owner;
    const auto b_owner = make("qos_lease_r", "");
    Participant& b = *b_owner;
    Reader<ObstacleAvoidance> reader(b, topics::kObstacleAvoidance);
    Writer<ObstacleAvoidance> writer(a, topics::kObstacleAvoidance);
    EXPECT_TRUE(eventually([&] { return writer.incompatible() >= 1; }));
    EXPECT_EQ(writer.matched(), 0);
  }
  {
    // A best-effort writer cannot serve a reliable reader.
    const auto a_owner = make("qos_be_w", "");
    Participant& a = *a_owner;
    const auto b_owner = make("qos_rel_r", "reliability=reliable");
    Participant& b = *b_owner;
    Reader<Altimeter> reader(b, topics::kAltimeter);
    Writer<Altimeter> writer(a, topics::kAltimeter);
    EXPECT_TRUE(eventually([&] { return writer.incompatible() >= 1; }));
    EXPECT_EQ(writer.matched(), 0);
  }
}

/// Every line the default logger writes while it lives (create it before the participants and
/// destroy it after them: the logger's sinks are not guarded against concurrent changes).
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(512)) {
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  /// The lines that contain every one of `parts`.
  std::vector<std::string> with(const std::vector<std::string>& parts) const {
    std::vector<std::string> out;
    for (const std::string& line : sink_->last_formatted()) {
      if (std::all_of(parts.begin(), parts.end(),
                      [&](const std::string& p) { return line.find(p) != std::string::npos; })) {
        out.push_back(line);
      }
    }
    return out;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

std::string host_name() {
  char buf[256] = {};
  return gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string("unknown");
}

// Fast DDS's incompatible-QoS status names neither end; each participant's peer directory names
// both, the failed policy and both values, once per pair, whichever end appears first.
TEST(QosSettingsDds, AMismatchNamesBothEndsAndThePolicyOnceWhicheverComesFirst) {
  LogCapture log;
  const std::string who = "(pid " + std::to_string(getpid()) + " on host " + host_name() + ")";
  const std::string lease =
      "liveliness lease: the reader requests 250 ms, the writer offers 500 ms";
  for (const bool reader_first : {true, false}) {
    SCOPED_TRACE(reader_first ? "reader first" : "writer first");
    const std::string w_name = reader_first ? "named_w_late" : "named_w_early";
    const std::string r_name = reader_first ? "named_r_early" : "named_r_late";
    const auto w_owner = make(w_name, "lease_ms=500");
    const auto r_owner = make(r_name, "");
    std::unique_ptr<Reader<ObstacleAvoidance>> reader;
    std::unique_ptr<Writer<ObstacleAvoidance>> writer;
    if (reader_first) {
      reader = std::make_unique<Reader<ObstacleAvoidance>>(*r_owner, topics::kObstacleAvoidance);
      std::this_thread::sleep_for(300ms);
      writer = std::make_unique<Writer<ObstacleAvoidance>>(*w_owner, topics::kObstacleAvoidance);
    } else {
      writer = std::make_unique<Writer<ObstacleAvoidance>>(*w_owner, topics::kObstacleAvoidance);
      std::this_thread::sleep_for(300ms);
      reader = std::make_unique<Reader<ObstacleAvoidance>>(*r_owner, topics::kObstacleAvoidance);
    }
    ASSERT_TRUE(eventually(
        [&] { return w_owner->peers().mismatches() >= 1 && r_owner->peers().mismatches() >= 1; }));
    std::this_thread::sleep_for(300ms);  // nothing more comes
    EXPECT_EQ(w_owner->peers().mismatches(), 1u);
    EXPECT_EQ(r_owner->peers().mismatches(), 1u);
    EXPECT_EQ(writer->matched(), 0);
    EXPECT_EQ(log.with({"QoS MISMATCH on coop/ugv/oa: this writer ('" + w_name +
                        "') and the reader of '" + r_name + "' " + who + ": " + lease +
                        "; no data flows between them"})
                  .size(),
              1u);
    // Fast DDS's own callbacks (which name neither end) stay quiet once the pair is named.
    EXPECT_TRUE(log.with({"policy this writer does not offer"}).empty());
    EXPECT_TRUE(log.with({"policy this reader requests"}).empty());
    EXPECT_EQ(log.with({"QoS MISMATCH on coop/ugv/oa: this reader ('" + r_name +
                        "') and the writer of '" + w_name + "' " + who + ": " + lease})
                  .size(),
              1u);
  }
  {
    // Compatible ends: matched, nothing reported.
    const auto a = make("named_ok_w", "");
    const auto b = make("named_ok_r", "");
    Reader<ObstacleAvoidance> reader(*b, topics::kObstacleAvoidance);
    Writer<ObstacleAvoidance> writer(*a, topics::kObstacleAvoidance);
    ASSERT_TRUE(eventually([&] { return writer.matched() >= 1 && reader.matched() >= 1; }));
    EXPECT_EQ(a->peers().mismatches(), 0u);
    EXPECT_EQ(b->peers().mismatches(), 0u);
    EXPECT_TRUE(log.with({"named_ok_"}).empty());
  }
}

// Under a discovery server the agents are plain clients. The server tells a client of the
// endpoints on the topics it has endpoints on, compatible or not, so each end's directory still
// names the other (the compatible pair beside them shows that discovery went through the server).
TEST(QosSettingsDds, UnderADiscoveryServerAMismatchIsStillNamedAtBothEnds) {
  const char* const server_program = "/usr/bin/fast-discovery-server";
  ASSERT_EQ(::access(server_program, X_OK), 0) << server_program << " (Debian fastdds-tools)";
  LogCapture log;
  const int domain = testing::unique_domain();
  const std::string port = std::to_string(20000 + domain);
  testing::Process server({server_program, "-i", "0", "-l", "127.0.0.1", "-p", port, "-x",
                           "coop_discovery_server_local@" + default_profiles_file()});
  ::setenv(kDiscoveryServersEnv, ("127.0.0.1:" + port).c_str(), 1);
  ::setenv(kInterfaceEnv, "127.0.0.1", 1);
  struct Unset {
    ~Unset() {
      ::unsetenv(kDiscoveryServersEnv);
      ::unsetenv(kInterfaceEnv);
    }
  } unset;
  const auto client = [domain](const std::string& name, const std::string& qos) {
    auto p = std::make_unique<Participant>(ParticipantOptions{domain, "coop_hosts", "", name});
    p->set_qos_settings(runtime::parse_qos_settings(qos));
    return p;
  };
  const auto w_owner = client("ds_writer", "lease_ms=500");
  const auto r_owner = client("ds_reader", "");
  Writer<ObstacleAvoidance> writer(*w_owner, topics::kObstacleAvoidance);  // offers 500 ms
  Reader<ObstacleAvoidance> reader(*r_owner, topics::kObstacleAvoidance);  // requests 250 ms
  Writer<Altimeter> ok_writer(*w_owner, topics::kAltimeter);
  Reader<Altimeter> ok_reader(*r_owner, topics::kAltimeter);
  ASSERT_TRUE(eventually([&] { return ok_writer.matched() >= 1 && ok_reader.matched() >= 1; }, 15s))
      << "no discovery through the server";
  ASSERT_TRUE(eventually(
      [&] { return w_owner->peers().mismatches() >= 1 && r_owner->peers().mismatches() >= 1; },
      10s));
  EXPECT_EQ(writer.matched(), 0);
  const std::string lease =
      "liveliness lease: the reader requests 250 ms, the writer offers 500 ms";
  EXPECT_EQ(log.with({"QoS MISMATCH on coop/ugv/oa: this reader ('ds_reader') and the writer of "
                      "'ds_writer'",
                      lease})
                .size(),
            1u);
  EXPECT_EQ(log.with({"QoS MISMATCH on coop/ugv/oa: this writer ('ds_writer') and the reader of "
                      "'ds_reader'",
                      lease})
                .size(),
            1u);
  EXPECT_TRUE(server.running()) << server.stdout_text() << server.stderr_text();
}

// The count is on coop/status too (qos_mismatches), where coopctl launch and coop_monitor say it.
TEST(QosSettingsDds, AnAgentsStatusCountsItsMismatches) {
  const auto agent_p = make("mismatched_agent", "lease_ms=500");
  const auto other = make("status_watcher", "");
  runtime::StopFlag stop;
  CommonOptions options;
  options.domain = agent_p->domain();
  options.status_rate_hz = 20.0;
  AgentContext ctx("mismatched_agent", "ugv", *agent_p, stop, options);
  std::mutex mutex;
  std::uint32_t reported = 0;
  Reader<AgentStatus> status(*other, topics::kAgentStatus,
                             [&](const AgentStatus& s, const fdds::SampleInfo&) {
                               if (s.agent().to_string() == "mismatched_agent") {
                                 std::lock_guard<std::mutex> lock(mutex);
                                 reported = s.qos_mismatches();
                               }
                             });
  const auto seen = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return reported;
  };
  ASSERT_TRUE(eventually([&] { return status.matched() >= 1; }));
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(seen(), 0u) << "nothing incompatible yet";
  Writer<ObstacleAvoidance> writer(*agent_p, topics::kObstacleAvoidance);  // lease 500 ms
  Reader<ObstacleAvoidance> reader(*other, topics::kObstacleAvoidance);    // requests 250 ms
  EXPECT_TRUE(eventually([&] { return seen() == 1u; }));
}

// Same topic, another type (a stale build, a hand-written tool): Fast DDS never matches them and
// reports nothing; the directory does, at the coop end.
TEST(QosSettingsDds, AnotherTypeOnATopicIsReportedNotSilent) {
  LogCapture log;
  const auto a = make("typed_r", "");
  const auto b = make("typed_w", "");
  Reader<Altimeter> reader(*a, topics::kAltimeter);
  fdds::TypeSupport imu(new ImuPubSubType());
  ASSERT_EQ(imu.register_type(b->raw()), ReturnCode_t::RETCODE_OK);
  fdds::Topic* topic = b->raw()->create_topic(std::string(topics::kAltimeter.info.name),
                                              imu.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(topic, nullptr);
  fdds::DataWriter* w = b->publisher()->create_datawriter(topic, fdds::DATAWRITER_QOS_DEFAULT);
  ASSERT_NE(w, nullptr);
  EXPECT_TRUE(eventually([&] { return a->peers().mismatches() >= 1; }));
  EXPECT_EQ(log.with({"TYPE MISMATCH on coop/uav/altimeter: this reader ('typed_r') and the "
                      "writer of 'typed_w'",
                      "types: coop::Altimeter here, coop::Imu there"})
                .size(),
            1u);
  EXPECT_EQ(reader.matched(), 0);
  b->publisher()->delete_datawriter(w);
  b->raw()->delete_topic(topic);
}

TEST(QosSettingsDds, CoopQosEnvironmentIsTheDefault) {
  ASSERT_EQ(::setenv("COOP_QOS", "preset=reliable_streams,depth=4", 1), 0);
  Participant p(ParticipantOptions{testing::unique_domain(), "", "", "qos_env"});
  const auto w = detail::writer_qos(p, topics::kCamera.info, {});
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.history().depth, 4);
  // set_qos_settings wins over the environment.
  p.set_qos_settings({});
  EXPECT_EQ(detail::writer_qos(p, topics::kCamera.info, {}).history().depth, 1);
  ASSERT_EQ(::setenv("COOP_QOS", "depth=zero", 1), 0);
  Participant q(ParticipantOptions{testing::unique_domain(), "", "", "qos_env_bad"});
  try {
    detail::writer_qos(q, topics::kCamera.info, {});
    FAIL() << "a bad COOP_QOS was accepted";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("COOP_QOS='depth=zero': depth:"), std::string::npos)
        << e.what();
  }
  ::unsetenv("COOP_QOS");
}

}  // namespace
}  // namespace coop::dds
