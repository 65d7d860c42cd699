/// @file
/// Freshness of the localizer process's input streams, and once-only reporting of refused
/// samples. Plain C++ (no DDS, no logging): main.cpp logs what this reports.
#pragma once

#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace coop::localizer {

class InputWatch {
 public:
  /// A stream is stale when nothing arrived for `timeout_s` (a stream never heard of becomes
  /// stale `timeout_s` after the first update()).
  explicit InputWatch(double timeout_s) : timeout_s_(timeout_s) {}

  /// Registers a stream that is expected to arrive.
  void expect(const std::string& name) { streams_.emplace(name, Stream{}); }

  /// A sample of `name` arrived at `now_s`.
  void seen(const std::string& name, double now_s) {
    Stream& s = streams_[name];
    s.last_s = now_s;
    s.ever = true;
  }

  /// Re-evaluates every stream at `now_s`; returns the streams whose state changed since the
  /// previous call, with their new state (true = stale), in name order.
  std::vector<std::pair<std::string, bool>> update(double now_s) {
    if (!started_) {
      started_ = true;
      start_s_ = now_s;
    }
    std::vector<std::pair<std::string, bool>> changes;
    for (auto& [name, s] : streams_) {
      const double since = now_s - (s.ever ? s.last_s : start_s_);
      const bool stale = since > timeout_s_;
      if (stale != s.stale) {
        s.stale = stale;
        changes.emplace_back(name, stale);
      }
    }
    return changes;
  }

  /// Streams stale at the last update(), in name order.
  std::vector<std::string> stale() const {
    std::vector<std::string> out;
    for (const auto& [name, s] : streams_) {
      if (s.stale) {
        out.push_back(name);
      }
    }
    return out;
  }

  /// True the first time a refusal of this kind is reported (log it then, count it always).
  bool first_rejection(const std::string& kind) { return rejections_.insert(kind).second; }

 private:
  struct Stream {
    double last_s = 0.0;
    bool ever = false;
    bool stale = false;
  };
  double timeout_s_;
  bool started_ = false;
  double start_s_ = 0.0;
  std::map<std::string, Stream> streams_;
  std::set<std::string> rejections_;
};

}  // namespace coop::localizer
