/// @file
/// Real-time scheduling of a process: SCHED_FIFO for the control chain (README "Latency").
#pragma once

#include <string>

namespace coop::runtime {

/// Highest priority a coop process may ask for: 99 is left to the kernel's own threads
/// (watchdogs, migration), which a runaway control loop must not starve.
inline constexpr int kMaxFifoPriority = 98;

/// Puts the calling thread under SCHED_FIFO at `priority` (1..kMaxFifoPriority); threads it
/// creates afterwards inherit the policy, so a process calls this before it starts DDS. 0 leaves
/// the policy alone. Returns "" on success, else why it failed (out of range, or the kernel's
/// refusal with what it needs: root, CAP_SYS_NICE or an rtprio limit).
std::string set_fifo_priority(int priority);

/// Whether this process may set SCHED_FIFO at `priority`: tried on a short-lived thread of its
/// own, so the caller keeps its policy. Returns "" if so, else set_fifo_priority()'s reason.
std::string can_set_fifo_priority(int priority);

/// The calling thread's policy and priority, as text: "SCHED_FIFO 10", "SCHED_OTHER 0".
std::string describe_scheduling();

}  // namespace coop::runtime
