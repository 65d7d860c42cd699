/// @file
/// A reaction a DDS reader calls (on its own thread) that refers to locals of a scope: the reader
/// outlives the scope, so the reaction must be emptied, under its mutex, before the locals go.
#pragma once

#include <functional>
#include <mutex>

namespace coop::runtime {

/// Empties `fn` under `mutex` when it goes out of scope. Declare it after what `fn` refers to.
struct ClearOnExit {
  std::mutex& mutex;
  std::function<void()>& fn;
  ~ClearOnExit() {
    std::lock_guard<std::mutex> lock(mutex);
    fn = nullptr;
  }
};

}  // namespace coop::runtime
