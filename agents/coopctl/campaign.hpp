/// @file
/// `coopctl faults`: a fault campaign's outcome, read back from the run's recording. For each
/// injected fault (coop/events): whether and when the team detected it, whether and when it
/// recovered, the worst primary-task error meanwhile; and for the run: UGV collisions and
/// recording records lost.
#pragma once

#include <string>
#include <vector>

#include "report.hpp"

namespace coop::coopctl {

/// What the recording says happened around one fault.
struct FaultOutcome {
  double at_s = 0.0;
  std::string target;
  std::string signal;  ///< SIGKILL, SIGSTOP, ...
  std::string detection_rule;
  bool detected = false;
  double detection_s = -1.0;  ///< after the fault
  bool recovered = false;
  double recovery_s = -1.0;  ///< after the fault
  double max_ep = 0.0;       ///< max ||e_p|| from the fault to its recovery; NaN: no task cycle
};

struct CampaignOutcome {
  std::vector<FaultOutcome> faults;
  int collisions = 0;              ///< UGV contact onsets in the ground truth
  std::uint64_t lost_records = 0;  ///< unreadable bytes' records: errors + a truncated tail
  bool recording_finished = false;
  std::vector<std::string> warnings;
};

/// A recorded team event (coop/events).
struct RecordedEvent {
  double t = 0.0;
  std::string kind;
  std::string target;
  std::string detail;
};
/// A recorded agent status sample (coop/status).
struct RecordedStatus {
  double t = 0.0;
  std::string agent;
  std::string state;  ///< AGENT_RUNNING, AGENT_SAFE, ...
  std::string detail;
};

/// Judges every fault event of `events` against the task series and agent statuses. Pure.
CampaignOutcome judge_campaign(const RunSeries& run, const std::vector<RecordedEvent>& events,
                               const std::vector<RecordedStatus>& statuses);

/// Reads coop/events and coop/status from the recording, loads the task series, judges.
CampaignOutcome analyze_campaign(const std::string& mcap_path);

/// The terminal table and the totals line.
std::string campaign_table(const CampaignOutcome& c);
/// JSON: {"faults": [...], "totals": {...}}.
std::string campaign_json(const CampaignOutcome& c);

}  // namespace coop::coopctl
