/// @file
/// A Fast DDS discovery server on 127.0.0.1 for the processes this one starts (`coopctl scale
/// --discovery server`, `coopctl discovery-probe --server`): the server, and the variables that
/// make every participant started afterwards a client of it through the profile coop_hosts.
#pragma once

#include <string>

#include "supervisor.hpp"

namespace coop::coopctl {

inline constexpr const char* kDiscoveryServerProgram = "/usr/bin/fast-discovery-server";

/// True if the server program is installed (Debian fastdds-tools).
bool discovery_server_available();

/// Starts `fast-discovery-server -i 0 -l 127.0.0.1 -p PORT` (profile coop_discovery_server_local:
/// UDPv4 on 127.0.0.1 only) as "discovery_server" under `infra`, sets $COOP_DISCOVERY_SERVERS and
/// $COOP_INTERFACE for this process and its children, and waits 0.5 s for the server to listen.
/// Throws std::runtime_error if it exits.
void start_local_discovery_server(Supervisor& infra, int port);

/// Unsets the two variables again.
void forget_local_discovery_server();

}  // namespace coop::coopctl
