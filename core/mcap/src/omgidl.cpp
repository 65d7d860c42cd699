#include "coop/mcap/omgidl.hpp"

#include <set>
#include <sstream>
#include <vector>

#include "coop/mcap/records.hpp"

namespace coop::mcap {

namespace {

/// The file named by an `#include "x"` or `#include <x>` line (directories dropped), or "".
std::string included_file(const std::string& line) {
  const std::size_t hash = line.find_first_not_of(" \t");
  if (hash == std::string::npos || line.compare(hash, 8, "#include") != 0) {
    return {};
  }
  const std::size_t open = line.find_first_of("\"<", hash + 8);
  if (open == std::string::npos) {
    return {};
  }
  const std::size_t close = line.find_first_of("\">", open + 1);
  if (close == std::string::npos) {
    return {};
  }
  std::string name = line.substr(open + 1, close - open - 1);
  const std::size_t slash = name.find_last_of('/');
  return slash == std::string::npos ? name : name.substr(slash + 1);
}

void emit(const std::string& file, const std::map<std::string, std::string>& files,
          std::set<std::string>& done, std::set<std::string>& active, std::string& out,
          const std::string& from) {
  if (done.count(file) != 0 || active.count(file) != 0) {
    return;
  }
  const auto it = files.find(file);
  if (it == files.end()) {
    throw Error("IDL file '" + file + "'" + (from.empty() ? "" : " (included by " + from + ")") +
                " is not known");
  }
  active.insert(file);
  std::istringstream in(it->second);
  std::string body;
  std::string line;
  while (std::getline(in, line)) {
    const std::string dep = included_file(line);
    if (!dep.empty()) {
      emit(dep, files, done, active, out, file);
      body += "// " + line + " (inlined above)\n";
    } else {
      body += line + "\n";
    }
  }
  active.erase(file);
  done.insert(file);
  out += "// ---- " + file + " ----\n" + body;
}

}  // namespace

std::string omgidl_schema(const std::string& file,
                          const std::map<std::string, std::string>& files) {
  std::set<std::string> done;
  std::set<std::string> active;
  std::string out;
  emit(file, files, done, active, out, "");
  return out;
}

}  // namespace coop::mcap
