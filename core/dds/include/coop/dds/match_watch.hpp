/// @file
/// Endpoint matches of a participant, and a process-wide signal raised whenever one of this
/// process's writers or readers gains or loses a match (the Writer/Reader listeners raise it),
/// so coop/status can report discovery progress when it happens instead of at the next beat.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>

#include "coop/dds/participant.hpp"

namespace coop::dds {

/// A participant's endpoints and their current matches.
struct MatchCounts {
  std::uint32_t writers = 0;
  std::uint32_t readers = 0;
  std::uint32_t matched_readers = 0;  ///< sum over the writers of their matched readers
  std::uint32_t matched_writers = 0;  ///< sum over the readers of their matched writers
  bool operator==(const MatchCounts& o) const {
    return writers == o.writers && readers == o.readers && matched_readers == o.matched_readers &&
           matched_writers == o.matched_writers;
  }
  bool operator!=(const MatchCounts& o) const { return !(*this == o); }
};

/// Counts the endpoints of the participant's publisher and subscriber and their matches now.
inline MatchCounts count_matches(Participant& participant) {
  MatchCounts c;
  std::vector<eprosima::fastdds::dds::DataWriter*> writers;
  participant.publisher()->get_datawriters(writers);
  for (auto* w : writers) {
    eprosima::fastdds::dds::PublicationMatchedStatus s;
    if (w->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK) {
      c.matched_readers += static_cast<std::uint32_t>(s.current_count);
    }
  }
  std::vector<eprosima::fastdds::dds::DataReader*> readers;
  participant.subscriber()->get_datareaders(readers);
  for (auto* r : readers) {
    eprosima::fastdds::dds::SubscriptionMatchedStatus s;
    if (r->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK) {
      c.matched_writers += static_cast<std::uint32_t>(s.current_count);
    }
  }
  c.writers = static_cast<std::uint32_t>(writers.size());
  c.readers = static_cast<std::uint32_t>(readers.size());
  return c;
}

/// The process-wide match-change signal: a counter and a condition variable.
class MatchSignal {
 public:
  static MatchSignal& instance() {
    static MatchSignal signal;
    return signal;
  }
  /// Called by the endpoint listeners on every matched-status change.
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++changes_;
    }
    cv_.notify_all();
  }
  /// Wakes every waiter without a change (so it can re-check its stop condition, set before
  /// this call: taking the mutex orders the two, no waiter can miss it).
  void wake() {
    { std::lock_guard<std::mutex> lock(mutex_); }
    cv_.notify_all();
  }
  /// Waits until the change count differs from `*seen` (then updates it and returns true),
  /// until `deadline`, or until `stop()` returns true (both: false).
  bool wait(std::uint64_t* seen, std::chrono::steady_clock::time_point deadline,
            const std::function<bool()>& stop) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool changed = cv_.wait_until(lock, deadline, [&] {
      return changes_ != *seen || stop();
    }) && changes_ != *seen;
    *seen = changes_;
    return changed;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t changes_ = 0;
};

}  // namespace coop::dds
