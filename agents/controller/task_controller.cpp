#include "task_controller.hpp"

#include <functional>
#include <map>
#include <stdexcept>

namespace coop::controller {
namespace {

/// The paper's multi-task controller; the scheme comes from the mission of each cycle.
class MultiTask final : public TaskController {
 public:
  explicit MultiTask(const control::ControllerParams& params) : controller_(params) {}
  const char* kind() const override { return "multitask"; }
  const control::StepOutput& update(const control::StepInput& input,
                                    const control::Mission& mission) override {
    control::StepInput in = input;
    in.mission = &mission;
    return controller_.step(in);
  }

 private:
  control::MultiTaskController controller_;
};

/// Keeps the team in view with the UAV alone: Scheme 1, formation off, no navigation drift.
/// The UGVs receive zero commands (they still add their own obstacle avoidance, which the
/// UAV compensates, control.md 8.1). A deliberately different policy for replaceability.
class UavHold final : public TaskController {
 public:
  explicit UavHold(const control::ControllerParams& params) : controller_(params) {}
  const char* kind() const override { return "uav_hold"; }
  const control::StepOutput& update(const control::StepInput& input,
                                    const control::Mission& mission) override {
    hold_ = mission;
    hold_.scheme = control::Scheme::kScheme1;
    hold_.formation_enabled = false;
    hold_.v_nav_m_s.setZero();
    control::StepInput in = input;
    in.mission = &hold_;
    in.w_G_broadcast.reset();
    return controller_.step(in);
  }

 private:
  control::MultiTaskController controller_;
  control::Mission hold_;
};

using Factory = std::function<std::unique_ptr<TaskController>(const control::ControllerParams&)>;

const std::map<std::string, Factory>& registry() {
  static const std::map<std::string, Factory> kRegistry = {
      {"multitask", [](const auto& p) { return std::make_unique<MultiTask>(p); }},
      {"uav_hold", [](const auto& p) { return std::make_unique<UavHold>(p); }},
  };
  return kRegistry;
}

}  // namespace

std::unique_ptr<TaskController> make_task_controller(const std::string& kind,
                                                     const control::ControllerParams& params) {
  const auto it = registry().find(kind);
  if (it == registry().end()) {
    std::string known;
    for (const auto& k : task_controller_kinds()) {
      known += (known.empty() ? "" : ", ") + k;
    }
    throw std::invalid_argument("unknown controller kind '" + kind + "' (known: " + known + ")");
  }
  return it->second(params);
}

std::vector<std::string> task_controller_kinds() {
  std::vector<std::string> kinds;
  for (const auto& [name, factory] : registry()) {
    kinds.push_back(name);
  }
  return kinds;
}

}  // namespace coop::controller
