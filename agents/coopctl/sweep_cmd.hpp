/// @file
/// `coopctl sweep SCENARIO --grid SPEC`: runs one `coopctl launch` per cell of the grid (a child
/// process, on the cell's generated scenario file), probes the QoS the team's writers announce,
/// and turns each cell's recording and summary into a row of sweep.csv, a table and plots
/// (sweep.hpp holds the DDS-free part).
#pragma once

namespace coop::coopctl {

/// `coopctl sweep ...`; argv[0] is "sweep". Exit 0 when every cell ran, 1 when a cell failed or
/// the sweep was stopped, 2 for a bad command line or grid.
int sweep_command(int argc, char** argv);

}  // namespace coop::coopctl
