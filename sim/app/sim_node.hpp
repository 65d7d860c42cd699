/// @file
/// SimNode: the coop_sim process around coop::sim::World. It only wires the world to topics:
/// commands in (with validation and counting), sensor samples, ground truth and the clock out,
/// paced by the wall clock (realtime) or coordinating the lockstep protocol
/// (core/dds/include/coop/dds/step_driver.hpp).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/chain_latency.hpp"
#include "coop/runtime/marks.hpp"
#include "coop/sim/world.hpp"

namespace coop::sim {

struct SimNodeOptions {
  double tick_hz = 100.0;        ///< clock publication / lockstep granularity
  double clock_hz = 0.0;         ///< realtime: clock publications per sim s (0: every tick)
  double duration_s = 0.0;       ///< stop after this sim time (0 = run until stopped)
  double realtime_factor = 1.0;  ///< realtime mode: sim seconds per wall second
  std::vector<std::string> lockstep_agents;  ///< lockstep: agents the simulator waits for
  double lockstep_start_timeout_s = 60.0;    ///< lockstep: wait for every agent's announcement
};

class SimNode {
 public:
  SimNode(dds::AgentContext& ctx, const WorldConfig& config, const SimNodeOptions& options);
  ~SimNode();

  /// Runs until the duration elapses or a stop is requested. Returns the exit code.
  int run();

 private:
  struct PendingCommands {
    std::optional<RotorCommand> rotor;
    std::optional<UavVelocityCommand> uav_velocity;
    std::map<std::uint32_t, WheelCommand> wheels;
    std::map<std::uint32_t, UgvVelocityCommand> ugv_velocities;
  };

  int run_realtime();
  int run_lockstep();
  void advance_tick();
  void publish_clock(std::uint64_t tick, bool running, const std::vector<runtime::Mark>& marks);
  void apply_pending();
  void publish(const StepOutput& out);
  void reject(const std::string& what);
  /// True if a command stamped `stamp_s` claims a time more than 1 s past the simulator's: it
  /// would stay "fresh" for that long and shut out every honest command stamped before it.
  bool from_future(double stamp_s) const;
  std::vector<runtime::Mark> own_marks() const;
  /// Lockstep: queues a coop/events sample (kind "lockstep") about `agent`; published by
  /// publish_lockstep_events() from the simulation thread. Call with done_mutex_ held.
  void lockstep_event(const std::string& agent, const std::string& detail);
  void publish_lockstep_events();
  void update_status();
  /// A UGV command (wheel speeds, or velocity in ideal kinematics) derived from our own camera
  /// frame: the chain camera -> estimate -> command -> wheel command, ended here.
  void note_chain(std::uint32_t robot_id, const coop::Origin& origin, std::int64_t received_ns);
  std::string chain_summary(const runtime::LatencySummary& s) const;
  /// After every tick: the status every `status_every` ticks, and the stop once `done`.
  void end_tick(std::uint64_t& ticks_since_status, std::uint64_t status_every, bool done);

  dds::AgentContext& ctx_;
  SimNodeOptions options_;
  World world_;
  std::uint64_t steps_per_tick_;
  std::uint64_t tick_ = 0;
  std::chrono::steady_clock::time_point wall_start_;

  std::mutex pending_mutex_;
  PendingCommands pending_;
  std::mutex chain_mutex_;
  runtime::ChainLatency chain_;
  std::set<std::string> rejected_kinds_logged_;
  std::atomic<double> sim_time_s_{0.0};  ///< world time, for the commands' reader threads

  std::shared_ptr<runtime::MarkTable> marks_ = std::make_shared<runtime::MarkTable>();
  std::mutex done_mutex_;
  std::condition_variable done_cv_;
  std::map<std::string, std::map<std::uint64_t, std::vector<runtime::Mark>>> done_;
  /// Lockstep: the StepDone writer of each agent (its publication handle): a new one for a
  /// known agent means a new process replaced it (restarted after a kill), which may happen
  /// within one lockstep timeout, before the simulator (or anybody) missed a tick.
  std::map<std::string, std::array<std::uint8_t, 16>> done_writer_;
  std::vector<std::pair<std::string, std::string>> lockstep_events_;
  std::unique_ptr<dds::Writer<coop::TeamEvent>> events_;
  std::uint64_t lockstep_timeouts_ = 0;

  std::unique_ptr<dds::Writer<coop::Imu>> imu_;
  std::unique_ptr<dds::Writer<coop::Altimeter>> altimeter_;
  std::unique_ptr<dds::Writer<coop::VelocitySensor>> velocity_;
  std::unique_ptr<dds::Writer<coop::CameraFeatures>> camera_;
  std::unique_ptr<dds::Writer<coop::WheelEncoders>> encoders_;
  std::unique_ptr<dds::Writer<coop::LaserScan>> scan_;
  std::unique_ptr<dds::Writer<coop::GroundTruth>> truth_;
  std::unique_ptr<dds::Writer<coop::SimClock>> clock_;
  std::unique_ptr<dds::Reader<coop::RotorSpeedCommand>> rotor_reader_;
  std::unique_ptr<dds::Reader<coop::WheelSpeedCommand>> wheel_reader_;
  std::unique_ptr<dds::Reader<coop::UavVelocityCommand>> uav_velocity_reader_;
  std::unique_ptr<dds::Reader<coop::UgvVelocityCommand>> ugv_velocity_reader_;
  std::unique_ptr<dds::Reader<coop::StepDone>> done_reader_;

  // Reused message buffers (no allocation per sample once warmed up).
  coop::Imu imu_msg_;
  coop::Altimeter altimeter_msg_;
  coop::VelocitySensor velocity_msg_;
  coop::CameraFeatures camera_msg_;
  coop::WheelEncoders encoders_msg_;
  coop::LaserScan scan_msg_;
  coop::GroundTruth truth_msg_;
  coop::SimClock clock_msg_;
};

}  // namespace coop::sim
