/// @file
/// A small long-option parser shared by every coop process, so all of them accept the same
/// common options (--domain, --profile, --log-level, --name, ...) and report errors alike.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace coop::runtime {

/// Thrown for an unknown option, a missing value or a value that does not parse.
class OptionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses `--name value` and `--name=value` options into caller-owned variables.
class OptionParser {
 public:
  explicit OptionParser(std::string program, std::string summary = {});

  void add(const std::string& name, const std::string& help, std::string* target);
  void add(const std::string& name, const std::string& help, int* target);
  void add(const std::string& name, const std::string& help, unsigned* target);
  void add(const std::string& name, const std::string& help, double* target);
  /// A flag takes no value: `--name` sets it to true.
  void add_flag(const std::string& name, const std::string& help, bool* target);

  /// Parses argv[1..argc). Throws OptionError naming the offending option. Returns false when
  /// --help was given (the usage text is then available from usage()).
  bool parse(int argc, const char* const* argv);

  /// parse() with the outcome a command's main needs: std::nullopt to go on; 0 after printing
  /// the usage for --help; 2 after printing "<tool>: error: <why>" on stderr for a bad option.
  std::optional<int> parse_or_exit(int argc, const char* const* argv, const std::string& tool);

  /// Positional arguments left after the options.
  const std::vector<std::string>& positional() const { return positional_; }
  std::string usage() const;
  const std::string& program() const { return program_; }

 private:
  struct Option {
    std::string help;
    std::string default_text;
    bool is_flag = false;
    std::function<void(const std::string&)> assign;
  };
  void add_option(const std::string& name, Option option);

  std::string program_;
  std::string summary_;
  std::map<std::string, Option> options_;
  std::vector<std::string> order_;
  std::vector<std::string> positional_;
};

/// A comma-separated list of robot ids ("1,2,4", blanks around items allowed; "" is no id).
/// Throws OptionError naming `option` and the item that is not a decimal 32-bit id.
std::vector<std::uint32_t> parse_id_list(const std::string& csv, const std::string& option);

}  // namespace coop::runtime
