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
  explicit StepPlan(double loop_rate_hz) {
    if (!std::isfinite(loop_rate_hz) || loop_rate_hz <= 0.0) {
      throw std::invalid_argument("loop rate must be a finite number > 0 Hz");
    }
    half_period_s_ = 0.5 / loop_rate_hz;
  }

  /// What a step does.
  struct Step {
    bool run = false;     ///< run the full step
    bool wheels = false;  ///< and write its wheel command
  };

  /// An encoder sample was integrated at sim time `now_s`.
  Step on_encoders(double now_s) {
    // Half a microsecond of slack for sums of periods in floating point.
    if (full_ran_ && now_s + 5e-7 < last_full_s_ + half_period_s_) {
      return {};  // encoders faster than the loop: this one waits for the next
    }
    encoder_step_since_tick_ = true;
    return full(now_s);
  }

  /// A velocity command was accepted and its command step wrote the wheels.
  void on_command_step() { command_step_since_full_ = true; }

  /// The loop's tick at sim time `now_s`: a full step unless an encoder step ran since the
  /// previous tick.
  Step on_tick(double now_s) {
    const bool covered = encoder_step_since_tick_;
    encoder_step_since_tick_ = false;
    return covered ? Step{} : full(now_s);
  }

 private:
  Step full(double now_s) {
    full_ran_ = true;
    last_full_s_ = now_s;
    const bool wheels = !command_step_since_full_;
    command_step_since_full_ = false;
    return {true, wheels};
  }

  double half_period_s_ = 0.0;
  bool full_ran_ = false;
  double last_full_s_ = 0.0;
  bool encoder_step_since_tick_ = false;
  bool command_step_since_full_ = false;
};

}  // namespace coop::ugv
