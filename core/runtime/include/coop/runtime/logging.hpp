/// @file
/// spdlog set-up shared by every process: one default logger named after the agent.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

namespace coop::runtime {

/// Parses trace|debug|info|warn|error|critical|off. Returns nullopt for anything else.
std::optional<spdlog::level::level_enum> parse_log_level(const std::string& text);

/// Installs a stdout logger named `agent_name` as spdlog's default, with the pattern
/// `[time] [agent] [level] message`.
void setup_logging(const std::string& agent_name, spdlog::level::level_enum level);

/// Keeps a message that repeats from flooding a log: the first of a kind passes, the same text
/// again within `interval` is counted instead, and the next one let through after the interval
/// says how many were left out. (A library stuck in a loop can otherwise log a line per
/// microsecond: Fast DDS 2.9 on a wedged shared-memory port wrote 1.1 million in 30 s.)
/// Thread-safe; remembers at most `max_kinds` texts (the oldest are forgotten first).
class RepeatLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RepeatLimiter(Clock::duration interval = std::chrono::seconds(10),
                         std::size_t max_kinds = 256)
      : interval_(interval), max_kinds_(max_kinds) {}

  /// Whether to log `text` at `now`. On true, `*left_out` is how many of the same text were held
  /// back since it was last let through (0 the first time).
  bool admit(const std::string& text, Clock::time_point now, std::uint64_t* left_out);

 private:
  struct Kind {
    Clock::time_point last_logged;
    std::uint64_t held = 0;
  };
  Clock::duration interval_;
  std::size_t max_kinds_;
  std::mutex mutex_;
  std::map<std::string, Kind> kinds_;
};

}  // namespace coop::runtime
