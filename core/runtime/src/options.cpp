#include "coop/runtime/options.hpp"

#include <cstdio>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace coop::runtime {
namespace {

std::string format_double(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

double parse_double(const std::string& name, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw OptionError("--" + name + ": '" + text + "' is not a finite number");
  }
  return v;
}

long long parse_integer(const std::string& name, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    throw OptionError("--" + name + ": '" + text + "' is not an integer");
  }
  return v;
}

}  // namespace

OptionParser::OptionParser(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void OptionParser::add_option(const std::string& name, Option option) {
  if (options_.count(name) != 0) {
    throw std::logic_error("option --" + name + " registered twice");
  }
  order_.push_back(name);
  options_.emplace(name, std::move(option));
}

void OptionParser::add(const std::string& name, const std::string& help, std::string* target) {
  add_option(name, {help, *target, false, [target](const std::string& v) { *target = v; }});
}

void OptionParser::add(const std::string& name, const std::string& help, int* target) {
  add_option(name, {help, std::to_string(*target), false, [name, target](const std::string& v) {
                      const long long n = parse_integer(name, v);
                      if (n < INT32_MIN || n > INT32_MAX) {
                        throw OptionError("--" + name + ": " + v + " is out of range");
                      }
                      *target = static_cast<int>(n);
                    }});
}

void OptionParser::add(const std::string& name, const std::string& help, unsigned* target) {
  add_option(name, {help, std::to_string(*target), false, [name, target](const std::string& v) {
                      const long long n = parse_integer(name, v);
                      if (n < 0 || n > UINT32_MAX) {
                        throw OptionError("--" + name + ": " + v + " is out of range");
                      }
                      *target = static_cast<unsigned>(n);
                    }});
}

void OptionParser::add(const std::string& name, const std::string& help, double* target) {
  add_option(name, {help, format_double(*target), false,
                    [name, target](const std::string& v) { *target = parse_double(name, v); }});
}

void OptionParser::add_flag(const std::string& name, const std::string& help, bool* target) {
  add_option(name, {help, {}, true, [target](const std::string&) { *target = true; }});
}

std::optional<int> OptionParser::parse_or_exit(int argc, const char* const* argv,
                                               const std::string& tool) {
  try {
    if (!parse(argc, argv)) {
      std::fputs(usage().c_str(), stdout);
      return 0;
    }
  } catch (const OptionError& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool.c_str(), e.what());
    return 2;
  }
  return std::nullopt;
}

bool OptionParser::parse(int argc, const char* const* argv) {
  positional_.clear();
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      return false;
    }
    if (arg == "--") {
      for (++i; i < argc; ++i) {
        positional_.emplace_back(argv[i]);
      }
      break;
    }
    if (arg.rfind("--", 0) != 0) {
      positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const auto it = options_.find(name);
    if (it == options_.end()) {
      throw OptionError("unknown option --" + name + " (see --help)");
    }
    if (it->second.is_flag) {
      if (has_value) {
        throw OptionError("--" + name + " takes no value");
      }
      it->second.assign({});
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) {
        throw OptionError("--" + name + " needs a value");
      }
      value = argv[++i];
    }
    it->second.assign(value);
  }
  return true;
}

std::string OptionParser::usage() const {
  std::ostringstream out;
  out << "usage: " << program_ << " [options]\n";
  if (!summary_.empty()) {
    out << summary_ << "\n";
  }
  out << "options:\n";
  for (const auto& name : order_) {
    const Option& o = options_.at(name);
    out << "  --" << name << (o.is_flag ? "" : " VALUE") << "\n      " << o.help;
    if (!o.is_flag && !o.default_text.empty()) {
      out << " (default: " << o.default_text << ")";
    }
    out << "\n";
  }
  out << "  --help\n      print this text\n";
  return out.str();
}

std::vector<std::uint32_t> parse_id_list(const std::string& csv, const std::string& option) {
  std::vector<std::uint32_t> ids;
  std::stringstream in(csv);
  for (std::string item; std::getline(in, item, ',');) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    item = b == std::string::npos ? std::string() : item.substr(b, e - b + 1);
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(item.c_str(), &end, 10);
    if (item.empty() || item[0] == '-' || item[0] == '+' || end == nullptr || *end != '\0' ||
        errno == ERANGE || v > std::numeric_limits<std::uint32_t>::max()) {
      throw OptionError(option + ": '" + item + "' is not a robot id");
    }
    ids.push_back(static_cast<std::uint32_t>(v));
  }
  return ids;
}

}  // namespace coop::runtime
