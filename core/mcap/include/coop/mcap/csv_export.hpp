/// @file
/// One CSV per recorded topic, with named columns decoded from the omgidl schemas stored in
/// the MCAP file itself: log_time_ns, robot_id (when the type has one), then every field
/// (nested members joined with '.', fixed arrays as name[i], sequences in one cell as
/// "[a b c]"). JSON channels give log_time_ns,json; anything else log_time_ns,size,data_hex.
/// Unfinished recordings are read as far as they go.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace coop::mcap {

struct CsvFile {
  std::string topic;
  std::string path;
  std::uint64_t rows = 0;
  std::uint64_t undecodable = 0;  ///< samples skipped because their CDR did not decode
  std::string first_failure;
};

struct CsvExport {
  std::vector<CsvFile> files;
  std::vector<std::string> warnings;  ///< e.g. a truncated tail, a schema we cannot decode
  std::vector<std::string> errors;    ///< records the reader could not use
  bool ok() const;                    ///< no errors and every sample decoded
};

/// The CSV file name for a topic: "coop/sim/clock" -> "coop_sim_clock.csv".
std::string csv_file_name(const std::string& topic);

/// Writes `dir`/<topic>.csv for every topic of `mcap_path` (or only those in `topics` when it
/// is not empty). Throws std::runtime_error naming the file when the recording cannot be
/// opened or a CSV cannot be written.
CsvExport export_csv(const std::string& mcap_path, const std::string& dir,
                     const std::set<std::string>& topics = {});

}  // namespace coop::mcap
