/// @file
/// Translators for the mission: scenario file and coop::MissionSettings <-> control::Mission.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "coop/control/controller.hpp"
#include "scenario.pb.h"
#include "task.h"

namespace coop::controller {

control::Mission mission_from_scenario(const scenario::Mission& m);
control::Mission mission_from_idl(const coop::MissionSettings& m);
void mission_to_idl(const control::Mission& m, coop::MissionSettings& out);
const char* scheme_name(control::Scheme scheme);
/// "1", "2" or "2a" (the command-line spelling of the schemes); nullopt for anything else.
std::optional<control::Scheme> parse_scheme(const std::string& text);

/// Which coop/mission samples to consider: the topic may have several writers (the team's
/// coop_mission, `coopctl mission`), and a late joiner receives their transient-local samples in
/// any order, so only a revision newer than every one seen so far is taken.
class RevisionGate {
 public:
  /// True (and remembered) if `revision` is newer than every revision seen before.
  bool newer(std::uint32_t revision) {
    if (!is_newer(revision)) {
      return false;
    }
    accept(revision);
    return true;
  }
  /// True if `revision` is newer than every revision accepted so far (nothing remembered): a
  /// receiver that refuses the mission does not accept() it, so a refused mission with a high
  /// revision cannot shut out the valid ones that follow.
  bool is_newer(std::uint32_t revision) const { return !seen_ || revision > last_; }
  void accept(std::uint32_t revision) {
    seen_ = true;
    last_ = revision;
  }
  bool any() const { return seen_; }
  std::uint32_t last() const { return last_; }

 private:
  bool seen_ = false;
  std::uint32_t last_ = 0;
};

}  // namespace coop::controller
