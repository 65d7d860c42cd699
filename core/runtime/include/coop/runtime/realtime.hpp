/// @file
/// Real-time scheduling of a process: SCHED_FIFO and CPU affinity for the control chain
/// (README "The camera-to-wheel chain in real time").
#pragma once

#include <string>
#include <vector>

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

/// A set of CPUs in the kernel's list form ("1", "0-1", "0,2-3"; no spaces), as the sorted CPU
/// numbers without repeats. Throws std::invalid_argument naming the list and what is wrong in it:
/// an empty list or item, an item that is not N or N-M, a range that runs backwards, a CPU beyond
/// the kernel's 1024.
std::vector<int> parse_cpu_list(const std::string& text);

/// Sorted CPU numbers as list text, runs collapsed into ranges: {0, 1, 2, 5} -> "0-2,5".
std::string cpu_list_text(const std::vector<int>& cpus);

/// The CPUs this process may be given: online and in its cpuset (asked on a short-lived thread of
/// its own, so the caller's affinity stays), sorted.
std::vector<int> available_cpus();

/// Whether the calling thread could be restricted to the CPUs of `text`: "" if so, else why not
/// (the list's parse error, or "CPU 3 is not one this process may run on here (it may: 0-1)").
/// Changes nothing.
std::string can_use_cpus(const std::string& text);

/// Restricts the calling thread to the CPUs of `text`; threads it creates afterwards inherit the
/// mask, so a process calls this before it starts DDS. "" leaves the affinity alone. Returns ""
/// on success, else can_use_cpus()'s reason or the kernel's refusal; on failure nothing changed.
std::string set_cpu_affinity(const std::string& text);

/// The CPUs the calling thread may run on, as list text ("0-1").
std::string describe_cpu_affinity();

}  // namespace coop::runtime
