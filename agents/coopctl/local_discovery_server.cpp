#include "local_discovery_server.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "coop/dds/participant.hpp"

namespace coop::coopctl {

bool discovery_server_available() { return access(kDiscoveryServerProgram, X_OK) == 0; }

void start_local_discovery_server(Supervisor& infra, int port) {
  infra.start({"discovery_server",
               "discovery",
               {kDiscoveryServerProgram, "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port),
                "-x", "coop_discovery_server_local@" + dds::default_profiles_file()},
               false});
  // Inherited by every process started afterwards; read by this process's participants too.
  setenv(dds::kDiscoveryServersEnv, ("127.0.0.1:" + std::to_string(port)).c_str(), 1);
  setenv(dds::kInterfaceEnv, "127.0.0.1", 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  if (!infra.poll().empty()) {
    throw std::runtime_error("the discovery server exited: " +
                             infra.last_log_line("discovery_server"));
  }
}

void forget_local_discovery_server() {
  unsetenv(dds::kDiscoveryServersEnv);
  unsetenv(dds::kInterfaceEnv);
}

}  // namespace coop::coopctl
