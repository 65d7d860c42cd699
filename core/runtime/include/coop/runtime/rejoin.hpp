/// @file
/// A process restarted into a running team: its supervisor (coopctl launch, coopctl host) sets
/// kRejoinEnv=1 in the restarted process's environment. A lockstep agent then reads its periodic
/// inputs volatile: the writers' transient-local history (kept for the start race, see
/// coop::dds::detail::history_cutoff_ns) would arrive all at once at its match, seconds old.
#pragma once

#include <cstdlib>
#include <cstring>

namespace coop::runtime {

inline constexpr const char* kRejoinEnv = "COOP_REJOIN";

/// Whether this process was started as a restart (kRejoinEnv is "1").
inline bool rejoining() {
  const char* v = std::getenv(kRejoinEnv);
  return v != nullptr && std::strcmp(v, "1") == 0;
}

}  // namespace coop::runtime
