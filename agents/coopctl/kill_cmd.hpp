/// @file
/// `coopctl kill TARGET`: asks the coopctl launch running the team on a domain to inject a
/// fault (coop/faults/request), and waits for its answer on coop/events.
#pragma once

namespace coop::coopctl {

/// argv[0] is "kill". Exit code: 0 injected, 1 refused or no launch answered, 2 bad usage.
int kill_command(int argc, char** argv);

}  // namespace coop::coopctl
