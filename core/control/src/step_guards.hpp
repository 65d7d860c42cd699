// Input checks shared by control_step() and dense_control_step() (control.md section 12).
#pragma once

#include "coop/control/controller.hpp"

namespace coop::control::detail {

struct InputCheck {
  Status status = Status::kOk;
  const char* message = "";
  const char* bad_parameter = "";
  int offending_ugv = -1;
};

/// Resets `output` for N UGVs: zero velocities and diagnostics, ids copied (or 0..N-1).
void prepare_output(const StepInput& input, std::size_t n, StepOutput& output);

/// Section 9 step 1 for everything that does not need the projection: the mission in use,
/// sizes, finiteness, R_A in SO(3), the broadcast w_G and N >= 2. Sets `mission` to the mission
/// in use (even on error, never nullptr).
InputCheck check_step_input(const ControllerConfig& config, const StepInput& input,
                            const Mission*& mission);

/// Zeroes every velocity of `output` and every non-finite diagnostic; sets the status.
void make_safe(Status status, const char* message, int offending_ugv, StepOutput& output);

/// True when every velocity and diagnostic of `output` is finite.
bool output_is_finite(const StepOutput& output);

}  // namespace coop::control::detail
