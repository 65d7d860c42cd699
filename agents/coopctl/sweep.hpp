/// @file
/// `coopctl sweep`: the DDS-free part. A grid of settings (QoS, team size, rates, any scalar
/// scenario field) is parsed, enumerated into cells, and each cell's scenario is generated from
/// the base scenario; the figures of each cell's run (latency from its recording, task figures
/// from its summary) become one row of sweep.csv, a terminal table and gnuplot plots.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "coop/scenario/scenario.hpp"
#include "latency_stats.hpp"
#include "run_summary.pb.h"

namespace coop::coopctl::sweep {

/// A bad grid or value; what() names the key (and the value).
class SweepError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// One axis of the grid: a scenario key and the values it takes, in order.
struct Axis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses "KEY=V1,V2;KEY2=V3,...". Keys: `ugvs` (team size, 1..64), or a dotted path to a
/// scalar field of the scenario (idl/scenario.proto): `qos.reliability`, `qos.depth`,
/// `qos.transport`, `rates.camera_hz`, `mission.k_s`, `seed`, ... Enum values are matched without
/// case (best_effort = BEST_EFFORT). Checks the syntax only; check_grid checks the keys.
/// Throws SweepError: empty spec, item without '=', empty key or value, key given twice, more
/// than 1000 cells.
std::vector<Axis> parse_grid(std::string_view spec);

/// One point of the grid.
struct Cell {
  std::size_t index = 0;                                    ///< 1-based, in enumeration order
  std::vector<std::pair<std::string, std::string>> values;  ///< (key, value) per axis
  /// Folder name: "c03_reliability-reliable_ugvs-8_camera_hz-60" (last path component per key).
  std::string name;
  /// For tables and plot ticks: "reliable n8 camera_hz60" (values only, ugvs as nN, numbers
  /// prefixed with their field name).
  std::string label;
};

/// Every cell, the first axis varying slowest.
std::vector<Cell> enumerate_cells(const std::vector<Axis>& axes);

/// Sets one grid key on a scenario. Throws SweepError naming the key when it is unknown (with
/// the fields the message has), not a scalar, or the value does not parse as the field's type.
/// A qos.transport (or a preset that sets one) replaces the scenario's qos_profile.
void apply_setting(scenario::Scenario& s, const std::string& key, const std::string& value);

/// Replaces the team by `n` UGVs (ids 1..n). n equal to the scenario's count keeps its UGVs.
/// Otherwise they are placed evenly on a circle around the scenario's UGV centroid, starting
/// at the angle of its first UGV, each heading outward; the circle's radius is the scenario's
/// mean UGV distance from the centroid, grown (never shrunk) so that neighbours stay as far
/// apart as the scenario's (chord 2 r sin(pi / N)). When it grows by k, the formation radius
/// and the UAV's start (height, and offset from the centroid) grow by k too, so the camera
/// still sees the whole team and the task is the same up to scale. Throws SweepError outside
/// 1..64.
void set_team_size(scenario::Scenario& s, int n);

/// The base scenario with the cell's settings applied (in axis order), renamed
/// "<name>_c<index>", and validated like a scenario file (scenario::parse_scenario of its text,
/// `origin` naming it in errors). Throws SweepError naming the cell and the key, or
/// scenario::ScenarioError.
scenario::Scenario cell_scenario(const scenario::Scenario& base, const Cell& cell,
                                 const std::string& origin);

/// Every cell's scenario is generated once, so that a bad key or value fails before any run.
void check_grid(const scenario::Scenario& base, const std::vector<Axis>& axes);

/// Hop latency of one topic, microseconds.
struct Hop {
  std::string topic;
  latency::Distribution us;
  std::uint64_t lost = 0;
};

/// What a QoS probe saw of the writers the team announced in discovery.
struct ProbeFigures {
  bool ran = false;
  std::uint64_t writers = 0;       ///< coop/* writers discovered
  std::string camera_reliability;  ///< coop/uav/camera writer: "reliable" | "best_effort" | ""
  double ugv_cmd_deadline_ms =
      -1.0;  ///< coop/ugv/velocity_cmd writers' offered deadline (-1: none seen, 0: none)
  double ugv_oa_lease_ms =
      -1.0;  ///< coop/ugv/oa writers' liveliness lease (-1: none seen, 0: infinite)
};

/// The figures of one cell.
struct CellResult {
  Cell cell;
  std::string status = "not run";  ///< "ok", or why not
  int exit_code = -1;              ///< of coopctl launch
  double wall_s = 0.0;             ///< the launch's wall time
  // latency, from the recording
  std::uint64_t samples = 0;
  std::uint64_t lost = 0;  ///< every topic
  double loss_ratio = 0.0;
  std::uint64_t deadline_misses = 0;  ///< every topic with a deadline
  std::vector<Hop> hops;              ///< the control chain's topics, see chain_hops()
  std::string chain_topic;            ///< the UGV actuation topic measured end to end
  latency::Distribution chain_us;     ///< camera sample -> UGV actuation, end to end
  /// camera sample -> UGV velocity command received, end to end (no hold by the robot agent)
  latency::Distribution command_us;
  // task, from the run summary
  summary::RunSummary summary;
  ProbeFigures probe;
};

/// The chain's topics in the CSV (short names: camera, estimates, uav_cmd, ugv_cmd, ugv_act):
/// camera -> localizer estimate -> UAV and UGV velocity commands -> UGV actuation.
const std::vector<std::pair<std::string, std::string>>& chain_hops();

/// Fills the latency figures of `r` from a cell's report: every topic's losses and deadline
/// misses, the hops of chain_hops() (UGV actuation = coop/ugv/wheel_cmd when the recording has
/// derived samples of it, else coop/sim/ugv_velocity), and the end to end from the camera to
/// the UGV command and to the actuation.
void fill_latency(const latency::Report& report, CellResult& r);

/// The CSV: a header of named columns, one row per result. Columns: cell, label, one per grid
/// key (named by the key), status, exit_code, wall_s, samples, lost, loss_ratio,
/// deadline_misses, <hop>_hop_{p50,p90,p99,max}_us and <hop>_lost per chain hop, chain_topic,
/// chain_e2e_{p50,p90,p99,max}_us, ep_initial, ep_final, es_initial, es_final, ep_max_oa,
/// es_max_oa, min_clearance_m, records, probe_writers, probe_camera_reliability,
/// probe_ugv_cmd_deadline_ms, probe_ugv_oa_lease_ms. Empty fields for what was not measured.
std::string to_csv(const std::vector<Axis>& axes, const std::vector<CellResult>& results);

/// The column names of to_csv, in order.
std::vector<std::string> csv_columns(const std::vector<Axis>& axes);

/// The terminal table: one row per cell (label, status, end to end p50/p99 ms to the UGV
/// command and to the actuation, camera and UGV-command hop p50/p99 us, losses, deadline
/// misses, final |e_p| and |e_s|).
std::string format_table(const std::vector<CellResult>& results);

/// The gnuplot data file (tab-separated, one row per cell, a header comment naming the columns)
/// and the script that draws latency.png (end to end per cell: to the actuation p50/p90/p99/max,
/// to the UGV command p50/p99), hops.png
/// (p50 and p99 of each hop) and task_error.png (final and max |e_p|, |e_s|) from it.
std::string plot_data(const std::vector<CellResult>& results);
std::string plot_script(const std::string& title);
/// The PNG files plot_script draws.
const std::vector<std::string>& plot_files();

}  // namespace coop::coopctl::sweep
