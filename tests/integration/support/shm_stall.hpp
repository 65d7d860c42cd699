/// @file
/// Telling the Fast DDS 2.9 shared-memory stall after a kill -9 (README "Faults") from a fault of
/// ours, in tests that kill processes.
///
/// A process killed while it holds a shared-memory port's interprocess mutex (inside a push or a
/// pop) leaves it locked. Every push into that port then waits 1 s for the mutex, until Fast DDS
/// marks the port not ok and regenerates it. Whichever process waited logs one of the lines
/// that dds::is_shm_mutex_stall knows, as a Fast DDS warning. A test whose bound is about our own
/// failover repeats a run that met this stall, since the stall is not what it measures, and fails
/// on any other miss.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include <fastdds/dds/log/Log.hpp>

#include "coop/dds/participant.hpp"

namespace coop::testing {

/// The names of the files in `dir` (a run's logs/) that hold a stall line, comma-separated; empty
/// if none does.
inline std::string logs_with_shm_stall(const std::string& dir) {
  std::string names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (dds::is_shm_mutex_stall(text)) {
      names += (names.empty() ? "" : ", ") + entry.path().filename().string();
    }
  }
  return names;
}

/// Counts the stall lines Fast DDS logs in this (the test's) process, from construction on.
/// Fast DDS logs at Error verbosity by default; this raises it to Warning for the process.
/// (coop::dds::route_fastdds_log_to_spdlog, which agents call, clears every consumer: a test
/// process that calls it cannot use this.)
class ShmStallWatch {
 public:
  ShmStallWatch() : start_(counter().load()) {
    static const bool registered = [] {
      using eprosima::fastdds::dds::Log;
      Log::RegisterConsumer(std::make_unique<Consumer>());
      Log::SetVerbosity(Log::Warning);
      return true;
    }();
    (void)registered;
  }
  /// Stall lines logged in this process since construction.
  std::uint64_t seen() const {
    eprosima::fastdds::dds::Log::Flush();  // the log is written by a background thread
    return counter().load() - start_;
  }

 private:
  class Consumer : public eprosima::fastdds::dds::LogConsumer {
   public:
    void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
      if (dds::is_shm_mutex_stall(entry.message)) counter().fetch_add(1);
    }
  };
  static std::atomic<std::uint64_t>& counter() {
    static std::atomic<std::uint64_t> n{0};
    return n;
  }
  std::uint64_t start_;
};

}  // namespace coop::testing
