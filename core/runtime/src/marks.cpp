#include "coop/runtime/marks.hpp"

#include <algorithm>

namespace coop::runtime {

void MarkTable::note(const std::string& topic, const std::string& sender, std::uint64_t seq) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& h = highest_[{topic, sender}];
    h = std::max(h, seq);
  }
  cv_.notify_all();
}

std::uint64_t MarkTable::highest(const std::string& topic, const std::string& sender) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = highest_.find({topic, sender});
  return it == highest_.end() ? 0 : it->second;
}

bool MarkTable::reached_locked(const std::vector<Mark>& marks,
                               const std::function<bool(const Mark&)>& relevant,
                               std::vector<Mark>* missing) const {
  bool all = true;
  for (const Mark& m : marks) {
    if (relevant && !relevant(m)) {
      continue;
    }
    const auto it = highest_.find({m.topic, m.sender});
    if (it == highest_.end() || it->second < m.seq) {
      all = false;
      if (missing == nullptr) {
        return false;
      }
      missing->push_back(m);
    }
  }
  return all;
}

bool MarkTable::reached(const std::vector<Mark>& marks,
                        const std::function<bool(const Mark&)>& relevant) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return reached_locked(marks, relevant, nullptr);
}

bool MarkTable::wait(const std::vector<Mark>& marks,
                     const std::function<bool(const Mark&)>& relevant,
                     std::chrono::steady_clock::time_point deadline, const StopFlag& stop,
                     std::vector<Mark>* missing) const {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (reached_locked(marks, relevant, nullptr)) {
      return true;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline || stop.requested()) {
      if (missing != nullptr) {
        reached_locked(marks, relevant, missing);
      }
      return false;
    }
    // Short slices so that a stop request is seen promptly.
    cv_.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(20)));
  }
}

}  // namespace coop::runtime
