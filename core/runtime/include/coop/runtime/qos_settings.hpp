/// @file
/// QoS settings applied over coop's XML endpoint profiles (README "Transports and QoS"): the
/// common agent option `--qos` / `$COOP_QOS`, the scenario's `qos { }` and coopctl's sweeps all
/// speak this one vocabulary. DDS-free: the DDS layer (core/dds/src/endpoints.cpp) applies it.
///
/// Text form: comma-separated `key=value`, e.g. `reliability=reliable,depth=8,lease_ms=500`.
///   preset=NAME          a named bundle (below), applied first; explicit keys override it
///   reliability=best_effort|reliable   periodic streams (endpoint profiles stream, command,
///                        presence, and their _lockstep variants)
///   depth=N              keep-last history depth of the periodic streams, 1..256
///   deadline_scale=F     the topic table's deadlines times F, 0..1000 (0 = no deadline)
///   deadline_ms=X        explicit deadline of the topics that have one, ms (0 = none)
///   lease_ms=X           MANUAL_BY_TOPIC liveliness lease of command and presence, 10..600000
///   transport=shm_udp|udp|shm  the participant profile (coop_local, coop_udp_local,
///                        coop_shm_only)
/// Unset keys keep the XML profile's value. The same settings must be given to both ends of a
/// topic (every process of a team), or Fast DDS refuses the match (logged as QoS MISMATCH).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace coop::runtime {

/// A bad settings text or value; what() names the key.
class QosSettingsError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct QosSettings {
  std::string preset;                    ///< "" = none; see qos_preset_names()
  std::optional<bool> reliable;          ///< periodic streams: true reliable, false best effort
  std::optional<int> depth;              ///< periodic streams' keep-last depth
  std::optional<double> deadline_scale;  ///< x the table's deadlines (0 = none)
  std::optional<double> deadline_ms;     ///< explicit deadline where the table has one
  std::optional<double> lease_ms;        ///< command/presence liveliness lease
  std::string transport;                 ///< "" | shm_udp | udp | shm

  /// True when nothing is set: the XML profiles apply unchanged.
  bool empty() const;
  bool operator==(const QosSettings& o) const;
  bool operator!=(const QosSettings& o) const { return !(*this == o); }
};

/// Parses the text form (empty text = empty settings). Throws QosSettingsError naming the key:
/// unknown key, value out of range or not a number, both deadline forms, unknown preset.
QosSettings parse_qos_settings(std::string_view text);

/// The canonical text form (keys in the order above, numbers in shortest round-trip form);
/// parse_qos_settings(format_qos_settings(s)) == s. Empty settings give "".
std::string format_qos_settings(const QosSettings& s);

/// Checks every value's range (as parse does); throws QosSettingsError naming the key.
void validate_qos_settings(const QosSettings& s);

/// The preset expanded: its values, then every explicitly set key of `s` over them; preset
/// cleared. Throws QosSettingsError for an unknown preset.
QosSettings resolve_qos_settings(const QosSettings& s);

/// The settings of a named preset; nullopt if there is no such preset.
std::optional<QosSettings> qos_preset(std::string_view name);
/// Every preset name, in documentation order.
const std::vector<std::string>& qos_preset_names();

/// The participant profile of a transport ("shm_udp" -> "coop_local", "udp" ->
/// "coop_udp_local", "shm" -> "coop_shm_only"); "" for "" or an unknown name.
std::string transport_profile(std::string_view transport);

/// The deadline of a topic whose table deadline is `table_deadline_s` (0 = none) under the
/// settings: deadline_ms replaces a table deadline, deadline_scale multiplies it. Seconds, 0 =
/// none. The endpoints and `coopctl latency`'s deadline-miss count use this one rule.
double effective_deadline_s(double table_deadline_s, const QosSettings& s);

/// One line for logs: what the settings change, e.g. "periodic streams reliable keep-last 8,
/// lease 500 ms"; "XML profiles unchanged" when empty.
std::string describe_qos_settings(const QosSettings& s);

}  // namespace coop::runtime
