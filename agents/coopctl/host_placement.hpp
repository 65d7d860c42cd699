/// @file
/// One team over several hosts, the DDS-free part: which host runs which process (scenario
/// fields `hosts` and `placement`), where the Fast DDS discovery servers run, and the portable
/// form of a command line that a host daemon expands with its own build tree and files.
/// README "Several hosts".
#pragma once

#include <map>
#include <string>
#include <vector>

#include "coop/scenario/scenario.hpp"
#include "team_plan.hpp"

namespace coop::coopctl {

/// A Fast DDS discovery server: id k (GUID prefix of `fastdds discovery -i k`), address, port,
/// and the scenario host it runs on (empty when given with --discovery-servers).
struct DiscoveryEndpoint {
  int id = 0;
  std::string address;
  int port = 11811;
  std::string host;
};

/// Where each process of a launch runs.
struct TeamPlacement {
  std::string local_host;                      ///< the host of `coopctl launch`
  std::string local_address;                   ///< its address ($COOP_INTERFACE of local processes)
  std::vector<scenario::Host> hosts;           ///< scenario order
  std::map<std::string, std::string> host_of;  ///< process name -> host name (every process)
  std::vector<DiscoveryEndpoint> servers;      ///< every discovery server of the team
  bool start_servers = false;  ///< the launch starts them (the scenario's), else they run already

  bool distributed() const { return !hosts.empty(); }
  bool is_local(const std::string& process) const;
  const scenario::Host* host(const std::string& name) const;
  /// Hosts other than the local one that run at least one process (or a server), in order.
  std::vector<std::string> remote_hosts() const;
};

/// The IPv4 addresses of this machine's interfaces (getifaddrs), loopback excluded.
std::vector<std::string> local_ipv4_addresses();

/// Places a plan. `local_host`: the launcher's host by name (empty: the scenario host whose
/// address is one of `local_addresses`). `discovery_servers`: "A:P;B:P" given by the user (empty:
/// the scenario's hosts with a discovery_server_port, which the launch then starts). Throws
/// std::invalid_argument: unknown or ambiguous local host, a placement pattern that matches no
/// process, no discovery server, or none on the launching host when the launch starts them (the
/// daemons reach the launcher through one). A scenario without hosts gives an empty placement.
TeamPlacement place_team(const scenario::Scenario& s, const std::vector<ProcessSpec>& plan,
                         const std::string& local_host, const std::string& discovery_servers,
                         const std::vector<std::string>& local_addresses);

/// "A:P;B:P" (entry k = server id k; an empty entry skips an id), as $COOP_DISCOVERY_SERVERS.
std::string format_servers(const std::vector<DiscoveryEndpoint>& servers);
/// Parses that form (port default 11811). Throws std::invalid_argument naming the bad entry.
std::vector<DiscoveryEndpoint> parse_servers(const std::string& text);

/// Lease of the discovery servers (profile coop_discovery_server in coop_profiles.xml).
inline constexpr double kDiscoveryServerLeaseS = 3.0;
/// How long after its death a discovery server is restarted: at least one lease plus a second.
/// Its clients must first drop the dead instance (lease expired) and then find the new one as a
/// new server: a replacement that answers them sooner is taken for the old instance, whose
/// discovery state (what it acknowledged) it no longer has, and never learns of their endpoints.
double discovery_restart_delay_s(double restart_delay_s);

/// The process that runs discovery server `server` (Fast DDS's `fast-discovery-server`, which
/// `fastdds discovery` execs) with the profile coop_discovery_server of the host's profiles file
/// ("{profiles}"): name discovery_<id>, role discovery, restarted when it dies.
ProcessSpec discovery_server_process(const DiscoveryEndpoint& server);

/// The portable form of a command line for a host daemon: a leading `bin_dir`/ becomes "{bin}/",
/// an argument equal to `scenario_path` becomes "{scenario}".
std::vector<std::string> portable_argv(const std::vector<std::string>& argv,
                                       const std::string& bin_dir,
                                       const std::string& scenario_path);
/// The daemon's expansion: "{bin}/x" -> bin_dir/x, "{scenario}" -> scenario_path, "{profiles}"
/// (within an argument) -> profiles_file, and a bare command name in argv[0] (no '/') looked up
/// in $PATH (left as is when not found, so that the start fails with its name).
std::vector<std::string> expand_argv(const std::vector<std::string>& argv,
                                     const std::string& bin_dir, const std::string& scenario_path,
                                     const std::string& profiles_file);
/// `name` looked up in $PATH: the first executable match, or "" .
std::string find_in_path(const std::string& name);

/// A human-readable summary: hosts, servers, and which processes run where.
std::string describe_placement(const TeamPlacement& placement);

}  // namespace coop::coopctl
