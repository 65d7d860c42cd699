/// @file
/// Writer marks for the lockstep protocol: "writer W has published sample number S on topic T".
/// A MarkTable records the highest sequence number received per (topic, sender) and lets a
/// thread wait until a set of marks has been reached. No DDS here.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "coop/runtime/stop.hpp"

namespace coop::runtime {

struct Mark {
  std::string topic;
  std::string sender;
  std::uint64_t seq = 0;
};

/// Thread-safe table of the highest sequence number received per (topic, sender).
class MarkTable {
 public:
  /// Records that sample `seq` of `sender` on `topic` has been received (and processed).
  void note(const std::string& topic, const std::string& sender, std::uint64_t seq);
  std::uint64_t highest(const std::string& topic, const std::string& sender) const;
  /// True when every mark for which `relevant` holds has been reached.
  bool reached(const std::vector<Mark>& marks,
               const std::function<bool(const Mark&)>& relevant) const;
  /// Waits until reached(marks, relevant), the deadline, or a stop request. Returns true if
  /// reached; on false, `missing` (if given) lists the marks not reached.
  bool wait(const std::vector<Mark>& marks, const std::function<bool(const Mark&)>& relevant,
            std::chrono::steady_clock::time_point deadline, const StopFlag& stop,
            std::vector<Mark>* missing = nullptr) const;

 private:
  bool reached_locked(const std::vector<Mark>& marks,
                      const std::function<bool(const Mark&)>& relevant,
                      std::vector<Mark>* missing) const;

  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::map<std::pair<std::string, std::string>, std::uint64_t> highest_;
};

}  // namespace coop::runtime
