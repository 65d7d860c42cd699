/// @file
/// `coopctl bench`: the bare-metal baseline of one DDS hop on this machine, measured by ping-pong
/// between two processes inside a loopback-only network namespace: Cyclone DDS's ddsperf, a bare
/// Fast DDS probe (plain DomainParticipant / DataWriter / DataReader with the QoS of coop's XML
/// profiles) and coop's own coop::dds::Writer / Reader, with the same payload, QoS and pacing.
/// One-way latency is RTT / 2; coop's figures are reported as ratios to the bare probe.
/// Then a 4-hop chain of the bare probe and of coop: a source and a sink in the bench process,
/// three relay processes between them; one way = sink time - source stamp (steady clock).
#pragma once

#include <string>

namespace coop::coopctl {

/// True if the calling process's network namespace has no interface but `lo`; otherwise false
/// and `others` lists the other interfaces.
bool network_is_loopback_only(std::string* others);

/// Moves the calling process (which must not have started any thread yet) into a fresh network
/// namespace with only `lo`, up (root only). Returns an empty string on success, else why not.
std::string enter_loopback_namespace();

/// `coopctl bench ...`; argv[0] is "bench". Returns the exit code (0, 1 failure, 2 usage).
/// Runs the caller in a network namespace with nothing but lo: the caller's own if it is one,
/// else a fresh one (root, and no thread started yet). Returns "" and says which in `where`, or
/// why it could not (the caller must then not touch DDS).
std::string isolate_network(std::string* where);

int bench_command(int argc, char** argv);

}  // namespace coop::coopctl
