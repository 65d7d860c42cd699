#include "coop/dds/step_driver.hpp"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "coop/runtime/clock.hpp"
#include "coop/runtime/rate_loop.hpp"

namespace coop::dds {

std::vector<runtime::Mark> to_marks(const std::vector<WriterMark>& marks) {
  std::vector<runtime::Mark> out;
  out.reserve(marks.size());
  for (const WriterMark& m : marks) {
    out.push_back({m.topic().to_string(), m.sender().to_string(), m.seq()});
  }
  return out;
}

void append_marks(std::vector<WriterMark>& out, const std::vector<runtime::Mark>& marks) {
  for (const runtime::Mark& m : marks) {
    WriterMark w;
    w.topic(m.topic);
    w.sender(m.sender);
    w.seq(m.seq);
    out.push_back(w);
  }
}

namespace {
std::vector<std::string> split_csv(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) {
      out.push_back(item);
    }
  }
  return out;
}
}  // namespace

StepDriver::StepDriver(AgentContext& ctx, double rate_hz)
    : ctx_(ctx),
      period_s_(0.0),
      lockstep_(ctx.lockstep()),
      after_(split_csv(ctx.options().lockstep_after)) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0 || rate_hz > 10000.0) {
    throw std::invalid_argument("step rate must be in (0, 10000] Hz");
  }
  period_s_ = 1.0 / rate_hz;
  clock_reader_ = std::make_unique<Reader<SimClock>>(
      ctx.participant(), topics::kSimClock,
      [this](const SimClock& c, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex_);
        clock_.on_sample(c.header().sim_time_s(), c.tick_s(), runtime::wall_time_ns());
        if (lockstep_) {
          ticks_queue_.push_back(
              {c.tick(), c.header().sim_time_s(), c.tick_s(), to_marks(c.marks())});
        }
        cv_.notify_all();
      });
  if (lockstep_) {
    done_writer_ = std::make_unique<Writer<StepDone>>(ctx.participant(), topics::kStepDone);
    if (!after_.empty()) {
      done_reader_ = std::make_unique<Reader<StepDone>>(
          ctx.participant(), topics::kStepDone,
          [this](const StepDone& d, const eprosima::fastdds::dds::SampleInfo&) {
            const std::string agent = d.agent().to_string();
            std::lock_guard<std::mutex> lock(mutex_);
            for (const std::string& a : after_) {
              if (a == agent) {
                auto& ticks = upstream_done_[agent];
                ticks[d.tick()] = to_marks(d.marks());
                while (ticks.size() > 64) {
                  ticks.erase(ticks.begin());
                }
                cv_.notify_all();
              }
            }
          });
    }
  }
}

StepDriver::~StepDriver() = default;

double StepDriver::sim_time_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!clock_.known()) {
    return 0.0;
  }
  return lockstep_ ? clock_.last_sim_s() : clock_.now(runtime::wall_time_ns());
}

void StepDriver::run(const std::function<void(double)>& step, bool require_clock) {
  if (lockstep_) {
    run_lockstep(step);
  } else {
    run_realtime(step, require_clock);
  }
}

void StepDriver::run_realtime(const std::function<void(double)>& step, bool require_clock) {
  if (require_clock) {
    std::unique_lock<std::mutex> lock(mutex_);
    bool warned = false;
    while (!clock_.known() && !ctx_.stop_requested()) {
      if (!cv_.wait_for(lock, std::chrono::seconds(2), [this] { return clock_.known(); }) &&
          !warned) {
        spdlog::warn("waiting for {} (is coop_sim running on this domain?)",
                     topics::kSimClock.info.name);
        warned = true;
      }
    }
  }
  ctx_.run_loop(1.0 / period_s_, [&] {
    const double t = sim_time_s();
    ctx_.set_sim_time(t);
    step(t);
    ticks_.fetch_add(1);
  });
}

bool StepDriver::wait_upstream(std::uint64_t tick, std::vector<runtime::Mark>& marks) {
  // Half the simulator's timeout: an agent whose upstream died still answers the simulator in
  // time, so the loss of one agent does not drop everything downstream of it.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(0.5 * ctx_.options().lockstep_timeout_s));
  std::unique_lock<std::mutex> lock(mutex_);
  bool ok = true;
  for (const std::string& agent : after_) {
    const auto acked = [&](std::uint64_t k) {
      const auto it = upstream_done_.find(agent);
      return it != upstream_done_.end() && !it->second.empty() && it->second.rbegin()->first >= k;
    };
    if (late_upstream_.count(agent) != 0) {
      // Back once it acknowledges the previous tick (a restarted process does within a tick).
      if (!acked(tick - 1)) {
        continue;
      }
      spdlog::info("lockstep: {} is back, waiting for it again from tick {}", agent, tick);
      late_upstream_.erase(agent);
    }
    auto ready = [&] {
      const auto it = upstream_done_.find(agent);
      return ctx_.stop_requested() || (it != upstream_done_.end() && it->second.count(tick) != 0);
    };
    if (!cv_.wait_until(lock, deadline, ready)) {
      spdlog::warn(
          "lockstep tick {}: no StepDone from {} within {} s; going on without it until it "
          "acknowledges a tick again",
          tick, agent, 0.5 * ctx_.options().lockstep_timeout_s);
      late_upstream_.insert(agent);
      ok = false;
      continue;
    }
    const auto it = upstream_done_.find(agent);
    if (it != upstream_done_.end()) {
      const auto& m = it->second[tick];
      marks.insert(marks.end(), m.begin(), m.end());
    }
  }
  return ok;
}

void StepDriver::publish_done(std::uint64_t tick) {
  StepDone done;
  done.agent(ctx_.name());
  done.tick(tick);
  done.header().sim_time_s(ctx_.stop_requested() ? 0.0 : sim_time_s());
  std::vector<runtime::Mark> marks;
  for (const Output& o : outputs_) {
    const std::uint64_t seq = o.seq();
    if (seq > 0) {
      marks.push_back({o.topic, ctx_.participant().name(), seq});
    }
  }
  append_marks(done.marks(), marks);
  done_writer_->write(done);
}

void StepDriver::run_lockstep(const std::function<void(double)>& step) {
  spdlog::info("lockstep: waiting for coop_sim's first tick{}{}", after_.empty() ? "" : ", after ",
               ctx_.options().lockstep_after);
  const std::string self = ctx_.participant().name();
  const auto relevant = [this, &self](const runtime::Mark& m) {
    return m.sender != self && input_topics_.count(m.topic) != 0;
  };
  double next_due = -1.0;
  std::uint64_t last_tick = 0;
  while (!ctx_.stop_requested()) {
    Tick tick;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      while (ticks_queue_.empty() && !ctx_.stop_requested()) {
        if (last_tick == 0) {
          lock.unlock();
          publish_done(0);  // announce: the simulator waits for every expected agent
          lock.lock();
        }
        cv_.wait_for(lock, std::chrono::milliseconds(200));
      }
      if (ctx_.stop_requested()) {
        break;
      }
      // More than one tick waiting means the simulator went on without this agent (it was
      // dropped, or is a restarted process joining late): catch up with the newest tick rather
      // than replaying old ones, whose inputs are long gone.
      if (ticks_queue_.size() > 1) {
        spdlog::debug("lockstep: skipping {} old tick(s)", ticks_queue_.size() - 1);
        ticks_queue_.erase(ticks_queue_.begin(), ticks_queue_.end() - 1);
      }
      tick = std::move(ticks_queue_.front());
      ticks_queue_.pop_front();
    }
    if (tick.tick <= last_tick) {
      continue;  // a tick already seen (transient-local history replayed at a late match)
    }
    last_tick = tick.tick;
    std::vector<runtime::Mark> required = tick.marks;
    bool ok = wait_upstream(tick.tick, required);
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(ctx_.options().lockstep_timeout_s));
    std::vector<runtime::Mark> missing;
    if (!marks_->wait(required, relevant, deadline, ctx_.stop_flag(), &missing)) {
      if (ctx_.stop_requested()) {
        break;
      }
      ok = false;
      spdlog::warn(
          "lockstep tick {}: {} input sample(s) missing after {} s (first: {} from {} "
          "seq {})",
          tick.tick, missing.size(), ctx_.options().lockstep_timeout_s,
          missing.empty() ? "" : missing[0].topic, missing.empty() ? "" : missing[0].sender,
          missing.empty() ? 0 : missing[0].seq);
    }
    if (!ok) {
      timeouts_.fetch_add(1);
    }
    ctx_.set_sim_time(tick.sim_time_s);
    // Run the step when the tick reaches its due time (half a tick of tolerance).
    if (next_due < 0.0) {
      next_due = tick.sim_time_s;
    }
    if (tick.sim_time_s + 0.5 * tick.tick_s >= next_due) {
      step(tick.sim_time_s);
      while (next_due <= tick.sim_time_s + 0.5 * tick.tick_s) {
        next_due += period_s_;
      }
    }
    publish_done(tick.tick);
    ticks_.fetch_add(1);
  }
}

}  // namespace coop::dds
