#include "host_placement.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace coop::coopctl {
namespace {

bool is_ipv4(const std::string& address) {
  in_addr addr{};
  return ::inet_pton(AF_INET, address.c_str(), &addr) == 1;
}

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : sep) + item;
  return out;
}

}  // namespace

bool TeamPlacement::is_local(const std::string& process) const {
  const auto it = host_of.find(process);
  return it == host_of.end() || it->second == local_host;
}

const scenario::Host* TeamPlacement::host(const std::string& name) const {
  for (const auto& h : hosts) {
    if (h.name() == name) return &h;
  }
  return nullptr;
}

std::vector<std::string> TeamPlacement::remote_hosts() const {
  std::set<std::string> used;
  for (const auto& [process, h] : host_of) used.insert(h);
  if (start_servers) {
    for (const auto& s : servers) used.insert(s.host);
  }
  std::vector<std::string> out;
  for (const auto& h : hosts) {
    if (h.name() != local_host && used.count(h.name()) != 0) out.push_back(h.name());
  }
  return out;
}

std::vector<std::string> local_ipv4_addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) {
    return out;
  }
  for (const ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = "";
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (::inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text)) != nullptr &&
        !scenario::is_loopback_address(text)) {
      out.emplace_back(text);
    }
  }
  ::freeifaddrs(list);
  return out;
}

std::vector<DiscoveryEndpoint> parse_servers(const std::string& text) {
  std::vector<DiscoveryEndpoint> out;
  std::string compact;
  for (char c : text) {
    if (c != ' ' && c != '\t') compact += c;
  }
  std::stringstream in(compact);
  int id = 0;
  for (std::string entry; std::getline(in, entry, ';'); ++id) {
    if (entry.empty()) continue;
    DiscoveryEndpoint e;
    e.id = id;
    const std::size_t colon = entry.find(':');
    e.address = entry.substr(0, colon);
    if (colon != std::string::npos) {
      const std::string port = entry.substr(colon + 1);
      const bool digits =
          !port.empty() && port.size() <= 5 &&
          std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
      e.port = digits ? std::stoi(port) : -1;
    }
    if (!is_ipv4(e.address) || e.port < 1 || e.port > 65535) {
      throw std::invalid_argument("discovery server '" + entry +
                                  "': expected IPV4[:PORT] (e.g. 10.0.0.1:11811)");
    }
    out.push_back(e);
  }
  if (out.empty()) {
    throw std::invalid_argument("no discovery server in '" + text + "' (expected A:P;B:P)");
  }
  return out;
}

std::string format_servers(const std::vector<DiscoveryEndpoint>& servers) {
  std::string out;
  int next = 0;
  for (const auto& s : servers) {
    for (; next < s.id; ++next) out += next == 0 ? "" : ";";
    out += (next == 0 ? "" : ";") + s.address + ":" + std::to_string(s.port);
    next = s.id + 1;
  }
  return out;
}

TeamPlacement place_team(const scenario::Scenario& s, const std::vector<ProcessSpec>& plan,
                         const std::string& local_host, const std::string& discovery_servers,
                         const std::vector<std::string>& local_addresses) {
  TeamPlacement p;
  if (s.hosts().empty()) {
    return p;
  }
  p.hosts.assign(s.hosts().begin(), s.hosts().end());
  std::vector<std::string> names;
  for (const auto& h : p.hosts) names.push_back(h.name() + " " + h.address());
  if (!local_host.empty()) {
    if (p.host(local_host) == nullptr) {
      throw std::invalid_argument("--host '" + local_host + "' is not a host of the scenario (" +
                                  join(names) + ")");
    }
    p.local_host = local_host;
  } else {
    std::vector<std::string> mine;
    for (const auto& h : p.hosts) {
      // A loopback host (the only one: the scenario check) is this machine.
      if (scenario::is_loopback_address(h.address()) ||
          std::find(local_addresses.begin(), local_addresses.end(), h.address()) !=
              local_addresses.end()) {
        mine.push_back(h.name());
      }
    }
    if (mine.size() != 1) {
      throw std::invalid_argument(
          std::string(mine.empty() ? "this machine has none of the scenario's host addresses"
                                   : "this machine has the addresses of several hosts (" +
                                         join(mine) + ")") +
          " (" + join(names) + "): name the launching host with --host NAME");
    }
    p.local_host = mine.front();
  }
  p.local_address = p.host(p.local_host)->address();

  std::vector<std::string> globs;
  for (const auto& e : s.placement()) globs.push_back(e.process());
  const std::vector<int> match = first_matches(plan, globs, "placement");
  for (std::size_t i = 0; i < plan.size(); ++i) {
    // The recorder stays with the launch: the report is made from its recording.
    const bool placed = match[i] >= 0 && plan[i].role != "recorder";
    p.host_of[plan[i].name] = placed ? s.placement(match[i]).host() : p.local_host;
  }

  if (!discovery_servers.empty()) {
    p.servers = parse_servers(discovery_servers);
    for (auto& server : p.servers) {
      for (const auto& h : p.hosts) {
        if (h.address() == server.address) server.host = h.name();
      }
    }
  } else {
    int id = 0;
    for (const auto& h : p.hosts) {
      if (h.discovery_server_port() > 0) {
        p.servers.push_back(
            {id++, h.address(), static_cast<int>(h.discovery_server_port()), h.name()});
      }
    }
    if (p.servers.empty()) {
      throw std::invalid_argument(
          "no discovery server: give a host a discovery_server_port, or pass "
          "--discovery-servers A:P;B:P of servers already running");
    }
    p.start_servers = true;
    const bool here =
        std::any_of(p.servers.begin(), p.servers.end(),
                    [&](const DiscoveryEndpoint& e) { return e.host == p.local_host; });
    if (!here) {
      throw std::invalid_argument(
          "no discovery server on the launching host '" + p.local_host +
          "': the host daemons could not hear this launch before one runs; give it a "
          "discovery_server_port, or start the servers yourself and pass --discovery-servers");
    }
  }
  return p;
}

double discovery_restart_delay_s(double restart_delay_s) {
  return std::max(restart_delay_s, kDiscoveryServerLeaseS + 1.0);
}

ProcessSpec discovery_server_process(const DiscoveryEndpoint& server) {
  return {"discovery_" + std::to_string(server.id),
          "discovery",
          {"fast-discovery-server", "-i", std::to_string(server.id), "-l", server.address, "-p",
           std::to_string(server.port), "-x", "coop_discovery_server@{profiles}"},
          true};
}

std::vector<std::string> portable_argv(const std::vector<std::string>& argv,
                                       const std::string& bin_dir,
                                       const std::string& scenario_path) {
  std::vector<std::string> out = argv;
  const std::string prefix = bin_dir + "/";
  if (!out.empty() && !bin_dir.empty() && out[0].rfind(prefix, 0) == 0) {
    out[0] = "{bin}/" + out[0].substr(prefix.size());
  }
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (!scenario_path.empty() && out[i] == scenario_path) out[i] = "{scenario}";
  }
  return out;
}

std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

std::vector<std::string> expand_argv(const std::vector<std::string>& argv,
                                     const std::string& bin_dir, const std::string& scenario_path,
                                     const std::string& profiles_file) {
  std::vector<std::string> out = argv;
  if (!out.empty()) {
    if (out[0].rfind("{bin}/", 0) == 0) {
      out[0] = bin_dir + "/" + out[0].substr(6);
    } else if (out[0].find('/') == std::string::npos) {
      const std::string found = find_in_path(out[0]);
      if (!found.empty()) out[0] = found;
    }
  }
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i] == "{scenario}") out[i] = scenario_path;
    const std::size_t at = out[i].find("{profiles}");
    if (at != std::string::npos) out[i].replace(at, 10, profiles_file);
  }
  return out;
}

std::string describe_placement(const TeamPlacement& p) {
  std::string out = "hosts (" + std::to_string(p.hosts.size()) + "):\n";
  for (const auto& h : p.hosts) {
    std::vector<std::string> procs;
    for (const auto& [process, where] : p.host_of) {
      if (where == h.name()) procs.push_back(process);
    }
    std::string servers;
    for (const auto& s : p.servers) {
      if (s.host == h.name()) {
        servers += " discovery_" + std::to_string(s.id) + "@" + std::to_string(s.port);
      }
    }
    out += "  " + h.name() + " " + h.address() + (h.name() == p.local_host ? " (this host)" : "") +
           (servers.empty() ? "" : "," + servers) + ": " +
           (procs.empty() ? std::string("-") : join(procs, " ")) + "\n";
  }
  out += "discovery servers " + format_servers(p.servers) +
         (p.start_servers ? " (started by this launch)" : " (given; already running)") + "\n";
  return out;
}

}  // namespace coop::coopctl
