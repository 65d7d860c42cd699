#include "coop/runtime/qos_match.hpp"

#include <array>
#include <cmath>
#include <cstdio>

namespace coop::runtime {

namespace {

const char* durability_name(int kind) {
  static constexpr std::array<const char*, 4> kNames{"volatile", "transient local", "transient",
                                                     "persistent"};
  return kind >= 0 && kind < static_cast<int>(kNames.size())
             ? kNames[static_cast<std::size_t>(kind)]
             : "unknown";
}

const char* liveliness_name(int kind) {
  static constexpr std::array<const char*, 3> kNames{"automatic", "manual by participant",
                                                     "manual by topic"};
  return kind >= 0 && kind < static_cast<int>(kNames.size())
             ? kNames[static_cast<std::size_t>(kind)]
             : "unknown";
}

/// a > b, a negative period being infinite.
bool longer(double a, double b) {
  if (a < 0.0) {
    return b >= 0.0;
  }
  return b >= 0.0 && a > b;
}

std::string phrase(const char* policy, const std::string& requested, const std::string& offered) {
  return std::string(policy) + ": the reader requests " + requested + ", the writer offers " +
         offered;
}

}  // namespace

std::string period_text(double seconds) {
  if (seconds < 0.0 || !std::isfinite(seconds)) {
    return "infinite";
  }
  char buf[32];
  if (seconds < 1.0) {
    std::snprintf(buf, sizeof buf, "%g ms", seconds * 1e3);
  } else {
    std::snprintf(buf, sizeof buf, "%g s", seconds);
  }
  return buf;
}

std::vector<std::string> qos_conflicts(const EndpointQos& w, const EndpointQos& r) {
  std::vector<std::string> out;
  if (r.reliable && !w.reliable) {
    out.push_back(phrase("reliability", "reliable", "best effort"));
  }
  if (w.durability < r.durability) {
    out.push_back(
        phrase("durability", durability_name(r.durability), durability_name(w.durability)));
  }
  if (w.exclusive != r.exclusive) {
    out.push_back(phrase("ownership", r.exclusive ? "exclusive" : "shared",
                         w.exclusive ? "exclusive" : "shared"));
  }
  if (w.liveliness < r.liveliness) {
    out.push_back(
        phrase("liveliness kind", liveliness_name(r.liveliness), liveliness_name(w.liveliness)));
  }
  if (longer(w.lease_s, r.lease_s)) {
    out.push_back(phrase("liveliness lease", period_text(r.lease_s), period_text(w.lease_s)));
  }
  if (longer(w.deadline_s, r.deadline_s)) {
    out.push_back(phrase("deadline", period_text(r.deadline_s), period_text(w.deadline_s)));
  }
  return out;
}

std::string describe(const EndpointQos& q) {
  std::string out = q.reliable ? "reliable" : "best effort";
  out += std::string(", ") + durability_name(q.durability);
  out += q.exclusive ? ", exclusive" : ", shared";
  out += std::string(", liveliness ") + liveliness_name(q.liveliness);
  if (q.lease_s >= 0.0) {
    out += " " + period_text(q.lease_s);
  }
  out += q.deadline_s >= 0.0 ? ", deadline " + period_text(q.deadline_s) : ", no deadline";
  return out;
}

bool compatible(const EndpointQos& writer, const EndpointQos& reader) {
  return qos_conflicts(writer, reader).empty();
}

}  // namespace coop::runtime
