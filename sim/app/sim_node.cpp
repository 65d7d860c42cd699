#include "sim_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "coop/dds/step_driver.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/decimator.hpp"
#include "coop/runtime/rate_loop.hpp"

namespace coop::sim {

namespace {

void to_idl(const Eigen::Vector3d& v, coop::Vector3& out) {
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
}

void to_idl(const Eigen::Vector2d& v, coop::Vector2& out) {
  out.x(v.x());
  out.y(v.y());
}

void to_idl(const Eigen::Quaterniond& q, coop::Quaternion& out) {
  out.w(q.w());
  out.x(q.x());
  out.y(q.y());
  out.z(q.z());
}

bool finite(double v) { return std::isfinite(v); }

// Plausibility bounds of the actuation inputs: beyond them a sample is absurd and refused.
constexpr double kMaxUavSpeedM_S = 20.0;       // ideal-kinematics v_A
constexpr double kMaxYawRateRad_S = 10.0;      // ideal-kinematics yaw rate
constexpr double kMaxUgvSpeedM_S = 10.0;       // ideal-kinematics v_G + v_oa
constexpr double kMaxValidForS = 10.0;         // a command's own validity
constexpr double kMaxCommandLeadS = 1.0;       // stamped this far past the simulator's time
constexpr std::size_t kMaxLoggedKinds = 64;    // distinct rejection reasons logged
constexpr double kShortestAgentStaleS = 0.05;  // the UAV agent's IMU timeout (agents/uav)
// Real time: ticks late by up to this much (the process was descheduled on a loaded machine) run
// at once to keep sim time on the wall clock; a longer lag restarts the schedule (an overrun).
constexpr double kRealtimeCatchUpS = 0.1;

}  // namespace

SimNode::SimNode(dds::AgentContext& ctx, const WorldConfig& config, const SimNodeOptions& options)
    : ctx_(ctx), options_(options), world_(config) {
  if (!(options_.tick_hz > 0.0) || options_.tick_hz > config.physics_hz) {
    throw std::invalid_argument("tick rate must be in (0, physics_hz]");
  }
  const double per_tick = config.physics_hz / options_.tick_hz;
  steps_per_tick_ = static_cast<std::uint64_t>(std::llround(per_tick));
  if (std::abs(per_tick - static_cast<double>(steps_per_tick_)) > 1e-9) {
    throw std::invalid_argument("physics_hz must be a whole multiple of the tick rate");
  }
  if (!(options_.realtime_factor > 0.0 && options_.realtime_factor <= 1000.0)) {
    throw std::invalid_argument("--realtime-factor must be in (0, 1000]");
  }
  if (!(options_.clock_hz >= 0.0 && std::isfinite(options_.clock_hz))) {
    throw std::invalid_argument("rates.clock_hz must be a finite number >= 0 (0: every tick)");
  }
  if (options_.clock_hz > 0.0 && options_.clock_hz < options_.tick_hz &&
      1.0 / options_.clock_hz + 1.0 / options_.tick_hz > kShortestAgentStaleS + 1e-9) {
    spdlog::warn(
        "rates.clock_hz {} Hz: a clock period plus a tick exceeds {} s, the shortest input "
        "timeout of the agents (the UAV's IMU), which judge staleness in sim time carried on "
        "between clock samples: a stalled simulator may make their inputs look stale",
        options_.clock_hz, kShortestAgentStaleS);
  }
  auto& p = ctx.participant();
  imu_ = std::make_unique<dds::Writer<coop::Imu>>(p, dds::topics::kImu);
  altimeter_ = std::make_unique<dds::Writer<coop::Altimeter>>(p, dds::topics::kAltimeter);
  velocity_ = std::make_unique<dds::Writer<coop::VelocitySensor>>(p, dds::topics::kVelocitySensor);
  camera_ = std::make_unique<dds::Writer<coop::CameraFeatures>>(p, dds::topics::kCamera);
  encoders_ = std::make_unique<dds::Writer<coop::WheelEncoders>>(p, dds::topics::kEncoders);
  scan_ = std::make_unique<dds::Writer<coop::LaserScan>>(p, dds::topics::kLaserScan);
  truth_ = std::make_unique<dds::Writer<coop::GroundTruth>>(p, dds::topics::kGroundTruth);
  clock_ = std::make_unique<dds::Writer<coop::SimClock>>(p, dds::topics::kSimClock);

  if (config.ideal_kinematics) {
    uav_velocity_reader_ = std::make_unique<dds::Reader<coop::UavVelocityCommand>>(
        p, dds::topics::kUavActuation,
        [this](const coop::UavVelocityCommand& m, const eprosima::fastdds::dds::SampleInfo&) {
          const auto& v = m.velocity_m_s();
          if (!finite(v.x()) || !finite(v.y()) || !finite(v.z()) || !finite(m.yaw_rate_rad_s()) ||
              !finite(m.header().sim_time_s()) || !finite(m.valid_for_s())) {
            reject("non-finite UAV velocity actuation");
            return;
          }
          if (std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z()) > kMaxUavSpeedM_S ||
              std::abs(m.yaw_rate_rad_s()) > kMaxYawRateRad_S || m.valid_for_s() < 0.0 ||
              m.valid_for_s() > kMaxValidForS || from_future(m.header().sim_time_s())) {
            reject("UAV velocity actuation out of range (speed, yaw rate, validity or stamp)");
            return;
          }
          UavVelocityCommand c;
          c.stamp_s = m.header().sim_time_s();
          c.velocity_m_s = {v.x(), v.y(), v.z()};
          c.yaw_rate_rad_s = m.yaw_rate_rad_s();
          c.valid_for_s = m.valid_for_s();
          std::lock_guard<std::mutex> lock(pending_mutex_);
          pending_.uav_velocity = c;
        });
    ugv_velocity_reader_ = std::make_unique<dds::Reader<coop::UgvVelocityCommand>>(
        p, dds::topics::kUgvActuation,
        [this](const coop::UgvVelocityCommand& m, const eprosima::fastdds::dds::SampleInfo&) {
          const std::int64_t received_ns = runtime::wall_time_ns();
          const auto& v = m.velocity_m_s();
          if (!finite(v.x()) || !finite(v.y()) || !finite(m.header().sim_time_s()) ||
              !finite(m.valid_for_s())) {
            reject("non-finite UGV velocity actuation");
            return;
          }
          if (!world_.ugv_index(m.robot_id())) {
            reject("UGV velocity actuation for unknown robot id " + std::to_string(m.robot_id()));
            return;
          }
          if (std::hypot(v.x(), v.y()) > kMaxUgvSpeedM_S || m.valid_for_s() < 0.0 ||
              m.valid_for_s() > kMaxValidForS || from_future(m.header().sim_time_s())) {
            reject("UGV velocity actuation out of range (speed, validity or stamp)");
            return;
          }
          UgvVelocityCommand c;
          c.robot_id = m.robot_id();
          c.stamp_s = m.header().sim_time_s();
          c.velocity_m_s = {v.x(), v.y()};
          c.valid_for_s = m.valid_for_s();
          note_chain(c.robot_id, m.header().origin(), received_ns);
          std::lock_guard<std::mutex> lock(pending_mutex_);
          pending_.ugv_velocities[c.robot_id] = c;
        });
    ctx.set_detail("ideal kinematics: actuated by coop/sim/uav_velocity, coop/sim/ugv_velocity");
  } else {
    rotor_reader_ = std::make_unique<dds::Reader<coop::RotorSpeedCommand>>(
        p, dds::topics::kRotorCmd,
        [this](const coop::RotorSpeedCommand& m, const eprosima::fastdds::dds::SampleInfo&) {
          RotorCommand c;
          c.stamp_s = m.header().sim_time_s();
          bool ok = finite(c.stamp_s);
          for (int i = 0; i < 4; ++i) {
            const double w = m.rotor_speed_rad_s()[static_cast<std::size_t>(i)];
            ok = ok && finite(w) && w >= 0.0 &&
                 w <= 2.0 * world_.config().uav.params.max_rotor_speed_rad_s;
            c.rotor_speed_rad_s[static_cast<std::size_t>(i)] = w;
          }
          if (!ok || from_future(c.stamp_s)) {
            reject("rotor command non-finite, negative, absurd or stamped in the future");
            return;
          }
          std::lock_guard<std::mutex> lock(pending_mutex_);
          pending_.rotor = c;
        });
    wheel_reader_ = std::make_unique<dds::Reader<coop::WheelSpeedCommand>>(
        p, dds::topics::kWheelCmd,
        [this](const coop::WheelSpeedCommand& m, const eprosima::fastdds::dds::SampleInfo&) {
          const std::int64_t received_ns = runtime::wall_time_ns();
          if (!finite(m.left_rad_s()) || !finite(m.right_rad_s()) ||
              !finite(m.header().sim_time_s())) {
            reject("non-finite wheel command");
            return;
          }
          if (!world_.ugv_index(m.robot_id())) {
            reject("wheel command for unknown robot id " + std::to_string(m.robot_id()));
            return;
          }
          const double max_wheel = 2.0 * world_.config().ugv_params.max_wheel_speed_rad_s;
          if (std::abs(m.left_rad_s()) > max_wheel || std::abs(m.right_rad_s()) > max_wheel ||
              from_future(m.header().sim_time_s())) {
            reject("wheel command absurd or stamped in the future");
            return;
          }
          WheelCommand c;
          c.robot_id = m.robot_id();
          c.stamp_s = m.header().sim_time_s();
          c.left_rad_s = m.left_rad_s();
          c.right_rad_s = m.right_rad_s();
          note_chain(c.robot_id, m.header().origin(), received_ns);
          std::lock_guard<std::mutex> lock(pending_mutex_);
          pending_.wheels[c.robot_id] = c;
        });
  }
  if (rotor_reader_) rotor_reader_->set_mark_table(marks_);
  if (wheel_reader_) wheel_reader_->set_mark_table(marks_);
  if (uav_velocity_reader_) uav_velocity_reader_->set_mark_table(marks_);
  if (ugv_velocity_reader_) ugv_velocity_reader_->set_mark_table(marks_);

  if (ctx.lockstep()) {
    events_ = std::make_unique<dds::Writer<coop::TeamEvent>>(p, dds::topics::kTeamEvents);
    done_reader_ = std::make_unique<dds::Reader<coop::StepDone>>(
        p, dds::topics::kStepDone,
        [this](const coop::StepDone& d, const eprosima::fastdds::dds::SampleInfo& info) {
          std::lock_guard<std::mutex> lock(done_mutex_);
          const std::string agent = d.agent().to_string();
          std::array<std::uint8_t, 16> writer{};
          for (std::size_t i = 0; i < writer.size(); ++i) {
            writer[i] = info.publication_handle.value[i];
          }
          const auto known = done_writer_.find(agent);
          if (known == done_writer_.end()) {
            done_writer_.emplace(agent, writer);
          } else if (known->second != writer) {
            known->second = writer;
            lockstep_event(agent, "replaced: a new process acknowledges its ticks (StepDone " +
                                      std::to_string(d.tick()) + ")");
          }
          auto& ticks = done_[agent];
          ticks[d.tick()] = dds::to_marks(d.marks());
          while (ticks.size() > 64) {
            ticks.erase(ticks.begin());
          }
          done_cv_.notify_all();
        });
  }
  spdlog::info(
      "world: {} UGV(s), {} obstacle(s), {} kinematics, physics {} Hz, tick {} Hz, seed {}",
      config.ugvs.size(), config.obstacles.size(), config.ideal_kinematics ? "ideal" : "full",
      config.physics_hz, options_.tick_hz, config.seed);
}

SimNode::~SimNode() = default;

void SimNode::lockstep_event(const std::string& agent, const std::string& detail) {
  spdlog::info("lockstep: {} {}", agent, detail);
  lockstep_events_.emplace_back(agent, detail);
}

void SimNode::publish_lockstep_events() {
  std::vector<std::pair<std::string, std::string>> events;
  {
    std::lock_guard<std::mutex> lock(done_mutex_);
    events.swap(lockstep_events_);
  }
  for (const auto& [agent, detail] : events) {
    coop::TeamEvent e;
    e.header().sim_time_s(world_.sim_time_s());
    e.kind("lockstep");
    e.target(agent.substr(0, 32));
    e.detail(detail.substr(0, 160));
    events_->write(e);
  }
}

void SimNode::reject(const std::string& what) {
  ctx_.count_rejected();
  std::lock_guard<std::mutex> lock(pending_mutex_);
  if (rejected_kinds_logged_.size() < kMaxLoggedKinds &&
      rejected_kinds_logged_.insert(what).second) {
    spdlog::warn("rejected: {} (further ones are only counted in coop/status){}", what,
                 rejected_kinds_logged_.size() == kMaxLoggedKinds
                     ? "; no other rejection reason will be logged"
                     : "");
  }
}

void SimNode::note_chain(std::uint32_t robot_id, const coop::Origin& origin,
                         std::int64_t received_ns) {
  if (origin.sender() != ctx_.participant().name()) {  // fixed_string: no copy per command
    return;  // not derived from our camera (a UGV's own re-send, or another origin)
  }
  std::lock_guard<std::mutex> lock(chain_mutex_);
  chain_.add(robot_id, origin.seq(), origin.wall_time_ns(), received_ns);
}

std::string SimNode::chain_summary(const runtime::LatencySummary& s) const {
  char line[160];
  std::snprintf(line, sizeof(line), "n %llu p50 %.0f p90 %.0f p99 %.0f max %.0f us",
                static_cast<unsigned long long>(s.count), s.p50_us, s.p90_us, s.p99_us, s.max_us);
  return line;
}

bool SimNode::from_future(double stamp_s) const {
  return stamp_s > sim_time_s_.load() + kMaxCommandLeadS;
}

void SimNode::apply_pending() {
  PendingCommands p;
  {
    std::lock_guard<std::mutex> lock(pending_mutex_);
    p = std::move(pending_);
    pending_ = {};
  }
  if (p.rotor) world_.set_rotor_command(*p.rotor);
  if (p.uav_velocity) world_.set_uav_velocity_command(*p.uav_velocity);
  for (const auto& [id, c] : p.wheels) world_.set_wheel_command(c);
  for (const auto& [id, c] : p.ugv_velocities) world_.set_ugv_velocity_command(c);
}

void SimNode::publish(const StepOutput& out) {
  if (out.imu.fresh) {
    const Imu& s = out.imu.sample;
    imu_msg_.header().sim_time_s(s.sim_time_s);
    to_idl(s.attitude, imu_msg_.attitude());
    to_idl(s.angular_velocity_rad_s, imu_msg_.angular_velocity_rad_s());
    to_idl(s.specific_force_m_s2, imu_msg_.specific_force_m_s2());
    imu_->write(imu_msg_);
  }
  if (out.altimeter.fresh) {
    altimeter_msg_.header().sim_time_s(out.altimeter.sample.sim_time_s);
    altimeter_msg_.height_m(out.altimeter.sample.height_m);
    altimeter_->write(altimeter_msg_);
  }
  if (out.velocity.fresh) {
    velocity_msg_.header().sim_time_s(out.velocity.sample.sim_time_s);
    to_idl(out.velocity.sample.velocity_m_s, velocity_msg_.velocity_m_s());
    velocity_->write(velocity_msg_);
  }
  if (out.camera.fresh) {
    const CameraFeatures& s = out.camera.sample;
    camera_msg_.header().sim_time_s(s.sim_time_s);
    camera_msg_.fx_px(s.fx_px);
    camera_msg_.fy_px(s.fy_px);
    camera_msg_.cx_px(s.cx_px);
    camera_msg_.cy_px(s.cy_px);
    camera_msg_.width_px(s.width_px);
    camera_msg_.height_px(s.height_px);
    auto& points = camera_msg_.points();
    points.resize(s.points.size());
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      points[i].u_px(s.points[i].u_px);
      points[i].v_px(s.points[i].v_px);
    }
    camera_->write(camera_msg_);
  }
  for (const UgvOutput& u : out.ugvs) {
    if (u.encoders.fresh) {
      const WheelEncoders& s = u.encoders.sample;
      encoders_msg_.header().sim_time_s(s.sim_time_s);
      encoders_msg_.robot_id(s.robot_id);
      encoders_msg_.left_angle_rad(s.left_angle_rad);
      encoders_msg_.right_angle_rad(s.right_angle_rad);
      encoders_msg_.left_rate_rad_s(s.left_rate_rad_s);
      encoders_msg_.right_rate_rad_s(s.right_rate_rad_s);
      encoders_->write(encoders_msg_);
    }
    if (u.scan.fresh) {
      const LaserScan& s = u.scan.sample;
      scan_msg_.header().sim_time_s(s.sim_time_s);
      scan_msg_.robot_id(s.robot_id);
      scan_msg_.angle_min_rad(s.angle_min_rad);
      scan_msg_.angle_increment_rad(s.angle_increment_rad);
      scan_msg_.range_min_m(s.range_min_m);
      scan_msg_.range_max_m(s.range_max_m);
      scan_msg_.ranges_m().assign(s.ranges_m.begin(), s.ranges_m.end());
      scan_->write(scan_msg_);
    }
  }
  if (out.ground_truth.fresh) {
    const GroundTruth& g = out.ground_truth.sample;
    truth_msg_.header().sim_time_s(g.sim_time_s);
    to_idl(g.uav.position_m, truth_msg_.uav().position_m());
    to_idl(g.uav.attitude, truth_msg_.uav().attitude());
    to_idl(g.uav.velocity_m_s, truth_msg_.uav().velocity_m_s());
    to_idl(g.uav.angular_velocity_rad_s, truth_msg_.uav().angular_velocity_rad_s());
    for (std::size_t i = 0; i < 4; ++i) {
      truth_msg_.uav().rotor_speed_rad_s()[i] = g.uav.rotor_speed_rad_s[i];
    }
    auto& ugvs = truth_msg_.ugvs();
    ugvs.resize(g.ugvs.size());
    for (std::size_t i = 0; i < g.ugvs.size(); ++i) {
      ugvs[i].robot_id(g.ugvs[i].robot_id);
      to_idl(g.ugvs[i].position_m, ugvs[i].position_m());
      to_idl(g.ugvs[i].axle_position_m, ugvs[i].axle_position_m());
      ugvs[i].heading_rad(g.ugvs[i].heading_rad);
      ugvs[i].linear_speed_m_s(g.ugvs[i].linear_speed_m_s);
      ugvs[i].angular_speed_rad_s(g.ugvs[i].angular_speed_rad_s);
      ugvs[i].in_contact(g.ugvs[i].in_contact);
    }
    auto& obstacles = truth_msg_.obstacles();
    obstacles.resize(g.obstacles.size());
    for (std::size_t i = 0; i < g.obstacles.size(); ++i) {
      to_idl(g.obstacles[i].center_m, obstacles[i].center_m());
      obstacles[i].radius_m(g.obstacles[i].radius_m);
    }
    truth_msg_.contacts(g.contacts);
    truth_->write(truth_msg_);
  }
}

std::vector<runtime::Mark> SimNode::own_marks() const {
  std::vector<runtime::Mark> marks;
  const std::string self = ctx_.participant().name();
  const auto add = [&](const auto& writer) {
    if (writer->seq() > 0) {
      marks.push_back({std::string(writer->info().name), self, writer->seq()});
    }
  };
  add(imu_);
  add(altimeter_);
  add(velocity_);
  add(camera_);
  add(encoders_);
  add(scan_);
  add(truth_);
  return marks;
}

void SimNode::advance_tick() {
  apply_pending();
  for (std::uint64_t i = 0; i < steps_per_tick_; ++i) {
    publish(world_.step());
  }
  sim_time_s_.store(world_.sim_time_s());
  ++tick_;
}

void SimNode::publish_clock(std::uint64_t tick, bool running,
                            const std::vector<runtime::Mark>& marks) {
  clock_msg_.header().sim_time_s(world_.sim_time_s());
  clock_msg_.tick(tick);
  clock_msg_.physics_step(world_.steps());
  clock_msg_.tick_s(1.0 / options_.tick_hz);
  clock_msg_.mode(ctx_.lockstep() ? TIME_MODE_LOCKSTEP : TIME_MODE_REALTIME);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  clock_msg_.real_time_factor(wall > 0.0 ? world_.sim_time_s() / wall : 0.0);
  clock_msg_.running(running);
  clock_msg_.marks().clear();
  dds::append_marks(clock_msg_.marks(), marks);
  clock_->write(clock_msg_);
  ctx_.set_sim_time(world_.sim_time_s());
}

void SimNode::update_status() {
  const SimStats& s = world_.stats();
  runtime::LatencySummary chain;
  {
    std::lock_guard<std::mutex> lock(chain_mutex_);
    chain = chain_.take_window();
  }
  char line[160];
  std::snprintf(line, sizeof(line),
                "t %.2f s rtf %.2f cmd uav %s ugv %u/%zu stale %llu/%llu contacts %llu%s",
                world_.sim_time_s(), clock_msg_.real_time_factor(),
                s.uav_command_fresh ? "fresh" : "STALE", s.ugv_commands_fresh,
                world_.config().ugvs.size(), static_cast<unsigned long long>(s.uav_stale_events),
                static_cast<unsigned long long>(s.ugv_stale_events),
                static_cast<unsigned long long>(s.contacts),
                lockstep_timeouts_ > 0 ? " lockstep-timeouts" : "");
  std::string detail = line;
  if (chain.count > 0) {  // the camera-to-wheel chain over this status period, as received here
    char c[48];
    std::snprintf(c, sizeof(c), " chain p50/p99 %.0f/%.0f us", chain.p50_us, chain.p99_us);
    detail += c;
  }
  ctx_.set_detail(detail);
}

int SimNode::run() {
  ctx_.set_state(AGENT_RUNNING);
  wall_start_ = std::chrono::steady_clock::now();
  const int rc = ctx_.lockstep() ? run_lockstep() : run_realtime();
  const SimStats& s = world_.stats();
  spdlog::info(
      "stopped at sim time {:.3f} s after {} steps: UAV stale events {}, UGV stale "
      "events {}, rejected commands {}, contacts {}",
      world_.sim_time_s(), s.steps, s.uav_stale_events, s.ugv_stale_events,
      ctx_.rejected() + s.rejected_commands, s.contacts);
  std::lock_guard<std::mutex> lock(chain_mutex_);
  if (chain_.count() > 0) {
    runtime::LatencySummary total = chain_.total();  // percentiles of a uniform sample
    total.count = chain_.count();
    // One line that coopctl scale reads back (scale_stats.hpp parse_sim_chain).
    spdlog::info(
        "chain camera -> UGV command received by the simulator (first per frame and "
        "robot, whole run): {}",
        chain_summary(total));
  }
  return rc;
}

void SimNode::end_tick(std::uint64_t& ticks_since_status, std::uint64_t status_every, bool done) {
  if (++ticks_since_status >= status_every) {
    ticks_since_status = 0;
    update_status();
  }
  if (done) {
    spdlog::info("duration {} s reached", options_.duration_s);
    ctx_.stop_flag().request();
  }
}

int SimNode::run_realtime() {
  std::uint64_t ticks_since_status = 0;
  const auto status_every = static_cast<std::uint64_t>(std::max(1.0, options_.tick_hz / 2.0));
  runtime::Decimator clock_gate(options_.clock_hz);  // scenario rates { clock_hz }
  ctx_.run_loop(
      options_.tick_hz * options_.realtime_factor,
      [&] {
        advance_tick();
        const bool done =
            options_.duration_s > 0.0 && world_.sim_time_s() + 1e-9 >= options_.duration_s;
        if (clock_gate.due(world_.sim_time_s()) || done) {
          publish_clock(tick_, !done, {});
        }
        end_tick(ticks_since_status, status_every, done);
      },
      kRealtimeCatchUpS);
  return 0;
}

int SimNode::run_lockstep() {
  const auto timeout = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(ctx_.options().lockstep_timeout_s));
  std::set<std::string> active(options_.lockstep_agents.begin(), options_.lockstep_agents.end());
  {
    spdlog::info("lockstep: waiting for {} agent(s) to announce themselves", active.size());
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(options_.lockstep_start_timeout_s));
    std::unique_lock<std::mutex> lock(done_mutex_);
    const auto all_announced = [&] {
      for (const std::string& a : active) {
        if (done_.count(a) == 0) {
          return false;
        }
      }
      return true;
    };
    while (!all_announced()) {
      if (ctx_.stop_requested()) {
        return 0;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        std::string missing;
        for (const std::string& a : active) {
          if (done_.count(a) == 0) {
            missing += (missing.empty() ? "" : ", ") + a;
          }
        }
        throw std::runtime_error("lockstep: these agents never announced themselves within " +
                                 std::to_string(options_.lockstep_start_timeout_s) +
                                 " s: " + missing);
      }
      done_cv_.wait_for(lock, std::chrono::milliseconds(50));
    }
  }
  spdlog::info("lockstep: every agent is here, starting");
  wall_start_ = std::chrono::steady_clock::now();
  std::vector<runtime::Mark> previous_marks;
  const auto relevant_commands = [this](const runtime::Mark& m) {
    return m.topic == dds::topics::kRotorCmd.info.name ||
           m.topic == dds::topics::kWheelCmd.info.name ||
           m.topic == dds::topics::kUavActuation.info.name ||
           m.topic == dds::topics::kUgvActuation.info.name;
  };
  std::uint64_t ticks_since_status = 0;
  const auto status_every = static_cast<std::uint64_t>(std::max(1.0, options_.tick_hz / 2.0));
  while (!ctx_.stop_requested()) {
    advance_tick();
    const bool done =
        options_.duration_s > 0.0 && world_.sim_time_s() + 1e-9 >= options_.duration_s;
    std::vector<runtime::Mark> marks = own_marks();
    marks.insert(marks.end(), previous_marks.begin(), previous_marks.end());
    publish_clock(tick_, !done, marks);
    previous_marks.clear();

    // Every active agent acknowledges this tick. A dropped agent (or its restarted process)
    // rejoins once it acknowledges the previous tick: that proves it hears the clock again, so
    // an agent that can announce itself but receives nothing never stalls the team again.
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    {
      std::unique_lock<std::mutex> lock(done_mutex_);
      for (const std::string& a : options_.lockstep_agents) {
        if (active.count(a) != 0) {
          continue;
        }
        const auto it = done_.find(a);
        if (it != done_.end() && !it->second.empty() && it->second.rbegin()->first + 1 >= tick_) {
          lockstep_event(a, "is back: acknowledged tick " +
                                std::to_string(it->second.rbegin()->first) +
                                ", waited for again from tick " + std::to_string(tick_));
          active.insert(a);
        }
      }
      for (auto it = active.begin(); it != active.end();) {
        const std::string& a = *it;
        const auto acked = [&] { return ctx_.stop_requested() || done_[a].count(tick_) != 0; };
        const bool got = done_cv_.wait_until(lock, deadline, acked);
        if (ctx_.stop_requested()) {
          break;
        }
        if (!got) {
          ++lockstep_timeouts_;
          spdlog::warn(
              "lockstep tick {}: no StepDone from {} within {} s; continuing without it "
              "until it acknowledges a tick again",
              tick_, a, ctx_.options().lockstep_timeout_s);
          lockstep_event(a, fmt::format("dropped: no StepDone for tick {} within {:g} s", tick_,
                                        ctx_.options().lockstep_timeout_s));
          done_[a].clear();
          it = active.erase(it);
          continue;
        }
        const auto& m = done_[a][tick_];
        previous_marks.insert(previous_marks.end(), m.begin(), m.end());
        ++it;
      }
    }
    publish_lockstep_events();
    std::vector<runtime::Mark> missing;
    if (!ctx_.stop_requested() &&
        !marks_->wait(previous_marks, relevant_commands, std::chrono::steady_clock::now() + timeout,
                      ctx_.stop_flag(), &missing)) {
      ++lockstep_timeouts_;
      spdlog::warn("lockstep tick {}: {} command sample(s) never arrived", tick_, missing.size());
    }
    end_tick(ticks_since_status, status_every, done);
  }
  return 0;
}

}  // namespace coop::sim
