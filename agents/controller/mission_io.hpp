/// @file
/// Translators for the mission: scenario file and coop::MissionSettings <-> control::Mission.
#pragma once

#include "coop/control/controller.hpp"
#include "scenario.pb.h"
#include "task.h"

namespace coop::controller {

control::Mission mission_from_scenario(const scenario::Mission& m);
control::Mission mission_from_idl(const coop::MissionSettings& m);
void mission_to_idl(const control::Mission& m, coop::MissionSettings& out);
const char* scheme_name(control::Scheme scheme);

}  // namespace coop::controller
