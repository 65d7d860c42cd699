/// @file
/// The simulator's time between its clock samples, for agents that step on their own wall-clock
/// timer (real-time mode).
#pragma once

#include <algorithm>
#include <cstdint>

namespace coop::runtime {

/// Carries the last `coop/sim/clock` sample on in wall time. The simulator may publish its clock
/// less often than it ticks (scenario `rates { clock_hz }`), and may run slower than real time
/// (an overloaded machine, `--realtime-factor`), so the estimate follows the pace the samples
/// show (sim seconds per wall second, measured over a quarter second) and goes at most one clock
/// period and one tick past the last sample (two ticks when the clock comes every tick). So a
/// simulator that stalls is not run ahead of by more than that, and inputs the agents judge
/// stale in sim time (the UAV's IMU after 50 ms) do not go stale because the simulator stalled.
class SimClockEstimate {
 public:
  /// A clock sample: its sim time, the tick length it reports (s) and its arrival (wall, ns).
  void on_sample(double sim_s, double tick_s, std::int64_t wall_ns) {
    const double d_sim = sim_s - sim_s_;
    if (known_ && d_sim < 0.0) {
      floor_s_ = 0.0;  // a new simulator: its time starts again
    }
    if (!known_ || d_sim <= 0.0 || d_sim > kMaxPeriodS) {
      // First sample, a restarted simulator or a stall: measure the pace afresh from here.
      anchor_sim_s_ = sim_s;
      anchor_wall_ns_ = wall_ns;
    } else {
      period_s_ = d_sim;
      const double d_wall = static_cast<double>(wall_ns - anchor_wall_ns_) * 1e-9;
      if (d_wall >= kPaceBaselineS) {
        // Over a baseline of a quarter second, the arrival jitter of single samples (ms) is a
        // percent of the pace, not a factor.
        pace_ = std::min((sim_s - anchor_sim_s_) / d_wall, kMaxPace);
        anchor_sim_s_ = sim_s;
        anchor_wall_ns_ = wall_ns;
      }
    }
    known_ = true;
    sim_s_ = sim_s;
    tick_s_ = tick_s > 0.0 ? tick_s : 0.0;
    wall_ns_ = wall_ns;
  }

  bool known() const { return known_; }
  /// Sim time of the last sample (-1 before the first).
  double last_sim_s() const { return known_ ? sim_s_ : -1.0; }
  /// Sim seconds per wall second (1 until a quarter second of samples has been seen).
  double pace() const { return pace_; }
  /// Sim time between the last two samples (0 until two have been seen).
  double period_s() const { return period_s_; }

  /// at(wall_ns), but never less than what it returned before (for the same simulator): what an
  /// agent stamps its outputs with, so that a sample arriving later than the pace predicted does
  /// not make them go back in time (the simulator refuses commands older than the last one).
  double now(std::int64_t wall_ns) {
    floor_s_ = std::max(floor_s_, at(wall_ns));
    return floor_s_;
  }

  /// Sim time at wall time `wall_ns` (0 before the first sample).
  double at(std::int64_t wall_ns) const {
    if (!known_) {
      return 0.0;
    }
    const double since = std::max(0.0, static_cast<double>(wall_ns - wall_ns_) * 1e-9);
    const double reach = std::max(tick_s_, period_s_) + tick_s_;
    return sim_s_ + std::min(since * pace_, reach);
  }

 private:
  static constexpr double kMaxPeriodS = 1.0;      ///< longer gaps are a stall, not a period
  static constexpr double kPaceBaselineS = 0.25;  ///< wall time the pace is measured over
  static constexpr double kMaxPace = 1000.0;      ///< the simulator's top --realtime-factor
  bool known_ = false;
  double sim_s_ = 0.0;
  double tick_s_ = 0.0;
  double period_s_ = 0.0;
  double pace_ = 1.0;
  std::int64_t wall_ns_ = 0;
  double anchor_sim_s_ = 0.0;
  std::int64_t anchor_wall_ns_ = 0;
  double floor_s_ = 0.0;
};

}  // namespace coop::runtime
