/// @file
/// `coopctl host --name H`: the host daemon of a team spread over several machines, one per
/// machine. It runs the processes a `coopctl launch` places on host H (coop/host/command),
/// supervises them with the launch's restart policy (the same Supervisor class as the launch),
/// reports their state (coop/host/status), and stops them when the launch says so, ends, or is
/// lost (its command writer's liveliness, 2 s). README "Several hosts".
#pragma once

namespace coop::coopctl {

/// coopctl host --name H [--domain D] [--interface ADDR] [--discovery-servers A:P;B:P]
///              [--bin-dir DIR] [--out DIR] [--log-level L]; argv[0] is "host".
int host_command(int argc, char** argv);

}  // namespace coop::coopctl
