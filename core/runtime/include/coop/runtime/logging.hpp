/// @file
/// spdlog set-up shared by every process: one default logger named after the agent.
#pragma once

#include <optional>
#include <string>

#include <spdlog/spdlog.h>

namespace coop::runtime {

/// Parses trace|debug|info|warn|error|critical|off. Returns nullopt for anything else.
std::optional<spdlog::level::level_enum> parse_log_level(const std::string& text);

/// Installs a stdout logger named `agent_name` as spdlog's default, with the pattern
/// `[time] [agent] [level] message`.
void setup_logging(const std::string& agent_name, spdlog::level::level_enum level);

}  // namespace coop::runtime
