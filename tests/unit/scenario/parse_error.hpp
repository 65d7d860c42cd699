/// @file
/// The scenario tests' one helper: the error a text gives, or "" when it parses.
#pragma once

#include <string>

#include "coop/scenario/scenario.hpp"

namespace coop::scenario::testing {

/// What parse_scenario(text, "scn.txtpb") throws, or "" when the text is a valid scenario.
inline std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "scn.txtpb");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace coop::scenario::testing
