/// @file
/// Scenario files: protobuf text format (schema idl/scenario.proto), loaded with errors that
/// name the file, line, column and field. No DDS here.
#pragma once

#include <stdexcept>
#include <string>

#include "coop/runtime/qos_settings.hpp"
#include "scenario.pb.h"

namespace coop::scenario {

/// A malformed or invalid scenario. what() reads "FILE:LINE:COLUMN: FIELD: problem".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses `path` and validates every value (ranges, duplicate ids, team size, overlaps at
/// start). Throws ScenarioError on the first problem; nothing is returned partially.
Scenario load_scenario_file(const std::string& path);

/// The same for text already in memory; `origin` names it in messages.
Scenario parse_scenario(const std::string& text, const std::string& origin);

/// The scenario's `qos { }` as the agents' `--qos` settings (preset kept, not expanded).
runtime::QosSettings qos_settings(const Scenario& s);

/// The participant profile the team runs on: qos.transport's profile if set, else qos_profile
/// ("" = the default). Validation refuses a transport that contradicts qos_profile.
std::string participant_profile(const Scenario& s);

/// True for a dotted-quad IPv4 address in 127.0.0.0/8: a scenario host at such an address is
/// this machine (a one-machine team with a discovery server).
bool is_loopback_address(const std::string& ipv4);

/// Largest team the DDS types carry (idl/common.idl kMaxUgvs).
inline constexpr int kMaxUgvs = 64;
/// Largest obstacle list the ground-truth type carries (idl/sim.idl).
inline constexpr int kMaxObstacles = 32;

}  // namespace coop::scenario
