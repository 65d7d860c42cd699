#include "coop/runtime/logging.hpp"

#include <spdlog/sinks/stdout_sinks.h>

namespace coop::runtime {

std::optional<spdlog::level::level_enum> parse_log_level(const std::string& text) {
  static const std::pair<const char*, spdlog::level::level_enum> kLevels[] = {
      {"trace", spdlog::level::trace}, {"debug", spdlog::level::debug},
      {"info", spdlog::level::info},   {"warn", spdlog::level::warn},
      {"error", spdlog::level::err},   {"critical", spdlog::level::critical},
      {"off", spdlog::level::off}};
  for (const auto& [name, level] : kLevels) {
    if (text == name) {
      return level;
    }
  }
  return std::nullopt;
}

void setup_logging(const std::string& agent_name, spdlog::level::level_enum level) {
  auto logger = std::make_shared<spdlog::logger>(agent_name,
                                                 std::make_shared<spdlog::sinks::stdout_sink_mt>());
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(level);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(std::move(logger));
}

bool RepeatLimiter::admit(const std::string& text, Clock::time_point now, std::uint64_t* left_out) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = kinds_.find(text);
  if (it == kinds_.end()) {
    if (kinds_.size() >= max_kinds_) {
      auto oldest = kinds_.begin();
      for (auto k = kinds_.begin(); k != kinds_.end(); ++k) {
        if (k->second.last_logged < oldest->second.last_logged) oldest = k;
      }
      kinds_.erase(oldest);
    }
    kinds_.emplace(text, Kind{now, 0});
    *left_out = 0;
    return true;
  }
  if (now - it->second.last_logged < interval_) {
    ++it->second.held;
    return false;
  }
  *left_out = it->second.held;
  it->second = Kind{now, 0};
  return true;
}

}  // namespace coop::runtime
