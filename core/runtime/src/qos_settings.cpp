#include "coop/runtime/qos_settings.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace coop::runtime {
namespace {

constexpr const char* kKeys =
    "preset, reliability, depth, deadline_scale, deadline_ms, lease_ms, transport";

std::string fmt(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

double number(const std::string& key, const std::string& value) {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v)) {
    throw QosSettingsError(key + ": '" + value + "' is not a finite number");
  }
  return v;
}

struct Preset {
  const char* name;
  const char* text;
};
// Keep in sync with the README ("Transports and QoS").
constexpr Preset kPresets[] = {
    {"defaults", ""},
    {"best_effort_streams", "reliability=best_effort,depth=1"},
    {"reliable_streams", "reliability=reliable,depth=8"},
    {"udp_only", "transport=udp"},
    {"shm_only", "transport=shm"},
    {"relaxed", "deadline_scale=2,lease_ms=1000"},
};

}  // namespace

bool QosSettings::empty() const { return *this == QosSettings{}; }

bool QosSettings::operator==(const QosSettings& o) const {
  return preset == o.preset && reliable == o.reliable && depth == o.depth &&
         deadline_scale == o.deadline_scale && deadline_ms == o.deadline_ms &&
         lease_ms == o.lease_ms && transport == o.transport;
}

void validate_qos_settings(const QosSettings& s) {
  if (!s.preset.empty() && !qos_preset(s.preset)) {
    std::string names;
    for (const auto& n : qos_preset_names()) names += (names.empty() ? "" : ", ") + n;
    throw QosSettingsError("preset: unknown preset '" + s.preset + "' (presets: " + names + ")");
  }
  if (s.depth && (*s.depth < 1 || *s.depth > 256)) {
    throw QosSettingsError("depth: " + std::to_string(*s.depth) + " is outside 1..256");
  }
  if (s.deadline_scale && !(std::isfinite(*s.deadline_scale) && *s.deadline_scale >= 0.0 &&
                            *s.deadline_scale <= 1000.0)) {
    throw QosSettingsError("deadline_scale: " + fmt(*s.deadline_scale) +
                           " is outside 0..1000 (0 = no deadline)");
  }
  if (s.deadline_ms &&
      !(std::isfinite(*s.deadline_ms) && *s.deadline_ms >= 0.0 && *s.deadline_ms <= 1e6)) {
    throw QosSettingsError("deadline_ms: " + fmt(*s.deadline_ms) +
                           " is outside 0..1000000 ms (0 = no deadline)");
  }
  if (s.deadline_scale && s.deadline_ms) {
    throw QosSettingsError("deadline_ms: give deadline_scale or deadline_ms, not both");
  }
  if (s.lease_ms && !(std::isfinite(*s.lease_ms) && *s.lease_ms >= 10.0 && *s.lease_ms <= 6e5)) {
    throw QosSettingsError("lease_ms: " + fmt(*s.lease_ms) + " is outside 10..600000 ms");
  }
  if (!s.transport.empty() && transport_profile(s.transport).empty()) {
    throw QosSettingsError("transport: '" + s.transport + "' is not shm_udp, udp or shm");
  }
}

QosSettings parse_qos_settings(std::string_view text) {
  QosSettings s;
  std::string_view rest = text;
  std::vector<std::string> seen;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string item = trim(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    if (item.empty()) {
      if (comma == std::string_view::npos && !seen.empty()) break;  // a trailing comma
      throw QosSettingsError("empty item in '" + std::string(text) + "' (expected key=value)");
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw QosSettingsError("'" + item + "' is not key=value (keys: " + kKeys + ")");
    }
    const std::string key = trim(std::string_view(item).substr(0, eq));
    const std::string value = trim(std::string_view(item).substr(eq + 1));
    for (const auto& k : seen) {
      if (k == key) throw QosSettingsError(key + ": given twice");
    }
    seen.push_back(key);
    if (key == "preset") {
      s.preset = value;
    } else if (key == "reliability") {
      if (value == "reliable") {
        s.reliable = true;
      } else if (value == "best_effort") {
        s.reliable = false;
      } else {
        throw QosSettingsError("reliability: '" + value + "' is not best_effort or reliable");
      }
    } else if (key == "depth") {
      const double v = number(key, value);
      if (v != std::floor(v) || v < 1 || v > 256) {
        throw QosSettingsError("depth: '" + value + "' is not an integer in 1..256");
      }
      s.depth = static_cast<int>(v);
    } else if (key == "deadline_scale") {
      s.deadline_scale = number(key, value);
    } else if (key == "deadline_ms") {
      s.deadline_ms = number(key, value);
    } else if (key == "lease_ms") {
      s.lease_ms = number(key, value);
    } else if (key == "transport") {
      s.transport = value;
    } else {
      throw QosSettingsError("unknown key '" + key + "' (keys: " + kKeys + ")");
    }
  }
  validate_qos_settings(s);
  return s;
}

std::string format_qos_settings(const QosSettings& s) {
  std::string out;
  const auto add = [&](const std::string& kv) { out += (out.empty() ? "" : ",") + kv; };
  if (!s.preset.empty()) add("preset=" + s.preset);
  if (s.reliable) add(std::string("reliability=") + (*s.reliable ? "reliable" : "best_effort"));
  if (s.depth) add("depth=" + std::to_string(*s.depth));
  if (s.deadline_scale) add("deadline_scale=" + fmt(*s.deadline_scale));
  if (s.deadline_ms) add("deadline_ms=" + fmt(*s.deadline_ms));
  if (s.lease_ms) add("lease_ms=" + fmt(*s.lease_ms));
  if (!s.transport.empty()) add("transport=" + s.transport);
  return out;
}

QosSettings resolve_qos_settings(const QosSettings& s) {
  validate_qos_settings(s);
  if (s.preset.empty()) return s;
  QosSettings out = *qos_preset(s.preset);
  if (s.reliable) out.reliable = s.reliable;
  if (s.depth) out.depth = s.depth;
  if (s.deadline_scale || s.deadline_ms) {
    out.deadline_scale = s.deadline_scale;
    out.deadline_ms = s.deadline_ms;
  }
  if (s.lease_ms) out.lease_ms = s.lease_ms;
  if (!s.transport.empty()) out.transport = s.transport;
  return out;
}

std::optional<QosSettings> qos_preset(std::string_view name) {
  for (const Preset& p : kPresets) {
    if (name == p.name) return parse_qos_settings(p.text);
  }
  return std::nullopt;
}

const std::vector<std::string>& qos_preset_names() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> v;
    for (const Preset& p : kPresets) v.emplace_back(p.name);
    return v;
  }();
  return kNames;
}

std::string transport_profile(std::string_view transport) {
  if (transport == "shm_udp") return "coop_local";
  if (transport == "udp") return "coop_udp_local";
  if (transport == "shm") return "coop_shm_only";
  return {};
}

double effective_deadline_s(double table_deadline_s, const QosSettings& s) {
  double deadline = table_deadline_s;
  if (s.deadline_ms && deadline > 0.0) {
    deadline = *s.deadline_ms * 1e-3;
  }
  if (s.deadline_scale) {
    deadline *= *s.deadline_scale;
  }
  return deadline;
}

std::string describe_qos_settings(const QosSettings& in) {
  const QosSettings s = resolve_qos_settings(in);
  std::vector<std::string> parts;
  if (s.reliable || s.depth) {
    std::string p = "periodic streams";
    if (s.reliable) p += *s.reliable ? " reliable" : " best effort";
    if (s.depth) p += " keep-last " + std::to_string(*s.depth);
    parts.push_back(p);
  }
  if (s.deadline_scale) {
    parts.push_back(*s.deadline_scale == 0.0 ? "no deadlines"
                                             : "deadlines x " + fmt(*s.deadline_scale));
  }
  if (s.deadline_ms) {
    parts.push_back(*s.deadline_ms == 0.0 ? "no deadlines"
                                          : "deadlines " + fmt(*s.deadline_ms) + " ms");
  }
  if (s.lease_ms)
    parts.push_back("presence (and lockstep command) lease " + fmt(*s.lease_ms) + " ms");
  if (!s.transport.empty()) {
    parts.push_back("transport " + s.transport + " (" + transport_profile(s.transport) + ")");
  }
  if (parts.empty()) return "XML profiles unchanged";
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : ", ") + p;
  return out;
}

}  // namespace coop::runtime
