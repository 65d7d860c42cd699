/// @file
/// `coopctl mission`: show or change a running team's mission (coop/mission) live.
#pragma once

namespace coop::coopctl {

/// argv[0] is "mission". Returns the exit code: 0 shown / applied and acknowledged by a
/// controller, 1 no team or no acknowledgement, 2 bad command line or invalid mission.
int mission_command(int argc, char** argv);

}  // namespace coop::coopctl
