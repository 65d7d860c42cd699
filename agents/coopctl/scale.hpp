/// @file
/// `coopctl scale`: launches teams of N UGVs in real time (a `coopctl launch` child on a
/// generated N-UGV scenario) and measures, for each N, the discovery time (launch start until
/// every agent reports all the matches its endpoints should have), the memory (PSS, threads)
/// of every process, the CPU of the whole team over a steady window, and the rates and losses
/// of every stream and the camera-to-wheel chain from the team's recording. The figures and
/// their definitions: agents/coopctl/README.md, section "Scale".
#pragma once

namespace coop::coopctl {

/// `coopctl scale ...`; argv[0] is "scale". Exit code 0 when every run measured (every agent
/// found and matched, nothing lost), 4 when a run missed one of those, 1 on a failure, 2 usage.
int scale_command(int argc, char** argv);

}  // namespace coop::coopctl
