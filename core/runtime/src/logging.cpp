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

}  // namespace coop::runtime
