/// @file
/// When a UGV agent steps in real time, and which steps write the wheel command.
///
/// Each encoder sample is integrated as it arrives; the full step (driver, wheels, v_oa, state)
/// runs right after it, on the same wake-up, instead of on a free-running loop tick of its own.
/// The simulator samples every robot's encoders in the same physics step, so the team's outputs
/// leave together and their readers (simulator, controller, weighting broadcaster) take them in
/// few wake-ups rather than one per robot at scattered times. A velocity command still acts at
/// once (a command step: wheels only), and the loop's tick is the fallback: it runs the full step
/// when no encoder step ran since the previous tick (encoders slower than the loop, late or
/// stale, so that the driver still stops the robot on stale inputs).
///
/// While the encoders come at least at the loop's rate, the loop's ticks have nothing to do, and
/// each still wakes the agent (about 30 us of CPU on this VM, 100 times a second per robot): the
/// tick then lets the loop leave out its next `max_idle_ticks` ticks (StepDriver::skip_ticks).
/// Should the encoders stop, the next tick that runs (at most max_idle_ticks + 1 periods later)
/// leaves nothing out (the last sample is by then over 1.25 periods old; it may itself be covered
/// by the samples of its skipped ticks), and from the tick after it every tick steps. So the
/// driver's encoder timeout still stops the robot on time as long as (max_idle_ticks + 1)
/// periods stay within half of that timeout (ugv_node.cpp).
///
/// One wheel command per cycle: a full step skips its wheel command when a command step already
/// wrote one since the previous full step (it was computed a fraction of a period ago from the
/// same odometry), so the wheels go out at the loop rate and not at loop rate + command rate.
#pragma once

#include <cmath>
#include <stdexcept>

namespace coop::ugv {

class StepPlan {
 public:
  /// @param loop_rate_hz the agent's control step rate, > 0. Encoder steps run at most about
  /// twice as often (one at least half a period after the previous full step).
  /// `max_idle_ticks`: ticks the loop may leave out after a tick that the encoders covered
  /// (0: every tick runs).
  explicit StepPlan(double loop_rate_hz, unsigned max_idle_ticks = 0)
      : max_idle_ticks_(max_idle_ticks) {
    if (!std::isfinite(loop_rate_hz) || loop_rate_hz <= 0.0) {
      throw std::invalid_argument("loop rate must be a finite number > 0 Hz");
    }
    period_s_ = 1.0 / loop_rate_hz;
    half_period_s_ = 0.5 * period_s_;
  }

  /// What a step does.
  struct Step {
    bool run = false;     ///< run the full step
    bool wheels = false;  ///< and write its wheel command
  };

  /// An encoder sample taken at sim time `sample_s` (its header's) was integrated at sim time
  /// `now_s`. Encoder steps are spaced by the samples' own times, so that samples which arrive
  /// bunched (a loaded machine delays one, the next comes on time) each still step.
  Step on_encoders(double now_s, double sample_s) {
    encoder_gap_s_ = encoder_seen_ ? sample_s - last_sample_s_ : -1.0;
    encoder_seen_ = true;
    last_sample_s_ = sample_s;
    last_arrival_s_ = now_s;
    // Half a microsecond of slack for sums of periods in floating point.
    if (encoder_full_ran_ && sample_s + 5e-7 < last_full_sample_s_ + half_period_s_) {
      return {};  // encoders faster than the loop: this one waits for the next
    }
    if (tick_full_ran_ && now_s + 5e-7 < last_tick_full_s_ + half_period_s_) {
      return {};  // the tick has just stepped (encoders slower than the loop)
    }
    encoder_full_ran_ = true;
    last_full_sample_s_ = sample_s;
    encoder_step_since_tick_ = true;
    return full();
  }

  /// A velocity command was accepted and its command step wrote the wheels.
  void on_command_step() { command_step_since_full_ = true; }

  /// The loop's tick at sim time `now_s`: a full step unless an encoder step ran since the
  /// previous tick.
  Step on_tick(double now_s) {
    const bool covered = encoder_step_since_tick_;
    encoder_step_since_tick_ = false;
    // The encoders cover the loop: a step since the previous tick, the last two samples at most
    // a period and a quarter apart, the last one at most that long ago.
    const double limit_s = 1.25 * period_s_;
    idle_ticks_ = covered && encoder_gap_s_ >= 0.0 && encoder_gap_s_ <= limit_s &&
                          now_s - last_arrival_s_ <= limit_s
                      ? max_idle_ticks_
                      : 0;
    if (covered) {
      return {};
    }
    tick_full_ran_ = true;
    last_tick_full_s_ = now_s;
    return full();
  }

  /// After on_tick: how many of the loop's next ticks it may leave out.
  unsigned idle_ticks() const { return idle_ticks_; }

 private:
  Step full() {
    const bool wheels = !command_step_since_full_;
    command_step_since_full_ = false;
    return {true, wheels};
  }

  unsigned max_idle_ticks_ = 0;
  unsigned idle_ticks_ = 0;
  double period_s_ = 0.0;
  double half_period_s_ = 0.0;
  bool encoder_seen_ = false;
  double last_sample_s_ = 0.0;   // the last encoder sample's own time
  double last_arrival_s_ = 0.0;  // and when it was integrated
  double encoder_gap_s_ = -1.0;  // between the last two samples' times
  bool encoder_full_ran_ = false;
  double last_full_sample_s_ = 0.0;  // sample time of the last encoder step
  bool tick_full_ran_ = false;
  double last_tick_full_s_ = 0.0;
  bool encoder_step_since_tick_ = false;
  bool command_step_since_full_ = false;
};

}  // namespace coop::ugv
