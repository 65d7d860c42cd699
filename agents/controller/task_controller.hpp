/// @file
/// The replaceable task controller: a small interface plus a registry, chosen by name in the
/// scenario (--kind). A new controller implements TaskController, registers a factory in
/// task_controller.cpp, and speaks the contract of README.md; no other agent changes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "coop/control/controller.hpp"

namespace coop::controller {

class TaskController {
 public:
  virtual ~TaskController() = default;
  /// Registry name.
  virtual const char* kind() const = 0;
  /// One control cycle over the active UGVs. `mission` is the current mission (already
  /// validated by the caller's translator; the control library re-checks it).
  virtual const control::StepOutput& update(const control::StepInput& input,
                                            const control::Mission& mission) = 0;
};

/// Registry: "multitask" (the paper's Scheme 1 / 2 / 2 adaptive, as the mission says) and
/// "uav_hold" (the UAV alone keeps every UGV in view; UGVs are commanded to stand still).
/// Throws std::invalid_argument naming the unknown kind and the known ones.
std::unique_ptr<TaskController> make_task_controller(const std::string& kind,
                                                     const control::ControllerParams& params);
std::vector<std::string> task_controller_kinds();

}  // namespace coop::controller
