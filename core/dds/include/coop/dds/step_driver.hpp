/// @file
/// Time for agents: the same agent code runs paced by the wall clock (realtime) or by the
/// simulator's ticks (lockstep), with sim time from coop/sim/clock in both.
///
/// Lockstep protocol (coop_sim is the coordinator):
///  1. Every lockstep agent announces itself with StepDone{tick 0} until the first tick arrives.
///  2. For tick k the simulator publishes the tick's sensor samples, then SimClock{k, marks}:
///     the marks name the last sample of each of its writers, plus every mark that the agents
///     reported for tick k-1.
///  3. An agent waits until it has received every marked sample of the topics it reads (and,
///     for agents named in --lockstep-after, their StepDone{k} and its marks), runs its step if
///     one is due at the tick's sim time, publishes its outputs, then StepDone{k, marks}.
///  4. The simulator waits for StepDone{k} of every live lockstep agent and for their marked
///     commands, applies them and advances one tick. An agent silent for --lockstep-timeout is
///     dropped; it (or its restarted process) rejoins once it acknowledges the previous tick.
/// An agent may announce itself before its readers are matched to their writers, so a tick's
/// clock or marked samples may be written before a reader exists for its writer. Every lockstep
/// QoS variant is transient local: such a reader gets them when it matches. A process that
/// (re)joins a running team leaves out the periodic samples written before it started
/// (detail::history_cutoff_ns), so it starts from the ticks it hears; one that its supervisor
/// restarted (runtime::rejoining) reads them volatile and is not sent that history at all.
/// Delivery order across topics is not guaranteed by DDS; the marks make the outcome
/// independent of it, so a lockstep run is deterministic. Every wait has a timeout
/// (--lockstep-timeout), logged and counted, so a dead peer cannot hang the team.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/marks.hpp"
#include "coop/runtime/sim_clock_estimate.hpp"

namespace coop::dds {

/// Converts between the IDL mark sequence and runtime marks.
std::vector<runtime::Mark> to_marks(const std::vector<WriterMark>& marks);
void append_marks(std::vector<WriterMark>& out, const std::vector<runtime::Mark>& marks);

class StepDriver {
 public:
  /// @param rate_hz how often the agent's step runs: in wall time (realtime) or in sim time
  ///        (lockstep); must be in (0, 10000].
  StepDriver(AgentContext& ctx, double rate_hz);
  ~StepDriver();
  StepDriver(const StepDriver&) = delete;
  StepDriver& operator=(const StepDriver&) = delete;

  /// Registers a callback reader as an input: lockstep waits for its marked samples.
  template <class T>
  void input(Reader<T>& reader) {
    reader.set_mark_table(marks_);
    input_topics_.insert(std::string(reader.info().name));
  }
  /// Registers a writer as an output: its sequence number goes into StepDone.
  template <class T>
  void output(Writer<T>& writer) {
    outputs_.push_back({std::string(writer.info().name), [&writer] { return writer.seq(); }});
  }

  /// Runs `step(sim_time_s)` until a stop is requested. In realtime mode the first step waits
  /// for the first SimClock sample unless `require_clock` is false.
  void run(const std::function<void(double sim_time_s)>& step, bool require_clock = true);

  /// Latest sim time known (realtime: the last clock sample carried on at the simulator's
  /// measured pace, by at most a clock period and a tick, never going back:
  /// runtime::SimClockEstimate::now).
  double sim_time_s() const;
  /// Realtime, from inside the step: leave out the next `ticks` steps of the loop (the agent's
  /// own events already step it; AgentContext::skip_loop_ticks). Lockstep: ignored.
  void skip_ticks(std::uint32_t ticks) {
    if (!lockstep_) {
      ctx_.skip_loop_ticks(ticks);
    }
  }
  bool lockstep() const { return lockstep_; }
  std::uint64_t ticks() const { return ticks_.load(); }
  std::uint64_t timeouts() const { return timeouts_.load(); }

 private:
  struct Output {
    std::string topic;
    std::function<std::uint64_t()> seq;
  };
  struct Tick {
    std::uint64_t tick = 0;
    double sim_time_s = 0.0;
    double tick_s = 0.0;
    std::vector<runtime::Mark> marks;
  };

  void run_realtime(const std::function<void(double)>& step, bool require_clock);
  void run_lockstep(const std::function<void(double)>& step);
  void publish_done(std::uint64_t tick);
  bool wait_upstream(std::uint64_t tick, std::vector<runtime::Mark>& marks);

  AgentContext& ctx_;
  double period_s_;
  bool lockstep_;
  std::vector<std::string> after_;
  std::shared_ptr<runtime::MarkTable> marks_ = std::make_shared<runtime::MarkTable>();
  std::set<std::string> input_topics_;
  std::vector<Output> outputs_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Tick> ticks_queue_;
  mutable runtime::SimClockEstimate clock_;  ///< realtime: sim time between clock samples
  std::map<std::string, std::map<std::uint64_t, std::vector<runtime::Mark>>> upstream_done_;
  std::set<std::string> late_upstream_;  ///< missed a tick: not waited for until it is back

  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> timeouts_{0};
  std::unique_ptr<Reader<SimClock>> clock_reader_;
  std::unique_ptr<Writer<StepDone>> done_writer_;
  std::unique_ptr<Reader<StepDone>> done_reader_;
};

}  // namespace coop::dds
