// coop_mcap_csv FILE --csv DIR [--topics a,b]: one CSV per recorded topic with named columns.
// CDR channels with an omgidl schema are decoded from the schema stored in the file: the
// columns are log_time_ns, robot_id (when the type has one), then every field (nested members
// joined with '.', fixed arrays as name[i], sequences in one cell as "[a b c]"). JSON channels
// give log_time_ns,json; anything else log_time_ns,size,data_hex. Unfinished files are read as
// far as they go (the warning is printed). Exit code: 0 done, 1 some samples could not be
// decoded, 2 bad command line or unreadable file.
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "coop/mcap/cdr.hpp"
#include "coop/mcap/reader.hpp"

namespace {

void usage() { std::fprintf(stderr, "usage: coop_mcap_csv FILE --csv DIR [--topics a,b]\n"); }

std::string cell(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) {
    return v;
  }
  std::string out = "\"";
  for (const char c : v) {
    out += c == '"' ? "\"\"" : std::string(1, c);
  }
  return out + "\"";
}

std::string file_name(const std::string& topic) {
  std::string name = topic;
  while (!name.empty() && name.front() == '/') {
    name.erase(0, 1);
  }
  for (char& c : name) {
    if (c == '/' || c == ' ' || c == ':') {
      c = '_';
    }
  }
  return (name.empty() ? "topic" : name) + ".csv";
}

std::string hex(const std::uint8_t* data, std::size_t size) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < size; ++i) {
    out += kDigits[data[i] >> 4];
    out += kDigits[data[i] & 15];
  }
  return out;
}

/// The CSV of one channel.
struct Table {
  std::ofstream out;
  std::string path;
  std::unique_ptr<coop::mcap::CdrSchema> schema;  ///< null: not decodable CDR
  bool json = false;
  long robot_column = -1;  ///< index of robot_id among the schema columns
  std::uint64_t rows = 0;
  std::uint64_t failures = 0;
  std::string first_failure;
};

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  std::string dir;
  std::set<std::string> topics;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv" && i + 1 < argc) {
      dir = argv[++i];
    } else if (a == "--topics" && i + 1 < argc) {
      std::stringstream in(argv[++i]);
      for (std::string t; std::getline(in, t, ',');) {
        if (!t.empty()) {
          topics.insert(t);
        }
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (path.empty() && !a.empty() && a[0] != '-') {
      path = a;
    } else {
      usage();
      return 2;
    }
  }
  if (path.empty() || dir.empty()) {
    usage();
    return 2;
  }
  try {
    std::filesystem::create_directories(dir);
    coop::mcap::Reader reader = coop::mcap::Reader::open(path);
    std::map<std::uint16_t, Table> tables;
    const auto table_for = [&](const coop::mcap::Channel& c) -> Table& {
      auto it = tables.find(c.id);
      if (it != tables.end()) {
        return it->second;
      }
      Table& t = tables[c.id];
      t.path = dir + "/" + file_name(c.topic);
      t.out.open(t.path);
      if (!t.out) {
        throw std::runtime_error("cannot write " + t.path);
      }
      const auto s = reader.schemas().find(c.schema_id);
      std::string header = "log_time_ns";
      if (c.message_encoding == "cdr" && s != reader.schemas().end() &&
          s->second.encoding == "omgidl") {
        try {
          t.schema = std::make_unique<coop::mcap::CdrSchema>(s->second.data, s->second.name);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "warning: %s: schema %s not decodable (%s); writing hex\n",
                       c.topic.c_str(), s->second.name.c_str(), e.what());
        }
      }
      if (t.schema) {
        const auto& cols = t.schema->columns();
        for (std::size_t i = 0; i < cols.size(); ++i) {
          if (cols[i] == "robot_id") {
            t.robot_column = static_cast<long>(i);
            header += ",robot_id";
          }
        }
        for (std::size_t i = 0; i < cols.size(); ++i) {
          if (static_cast<long>(i) != t.robot_column) {
            header += "," + cell(cols[i]);
          }
        }
      } else if (c.message_encoding == "json") {
        t.json = true;
        header += ",json";
      } else {
        header += ",size,data_hex";
      }
      t.out << header << "\n";
      return t;
    };
    const coop::mcap::ScanReport report = reader.scan([&](const coop::mcap::MessageView& m) {
      if (!topics.empty() && topics.count(m.channel->topic) == 0) {
        return;
      }
      Table& t = table_for(*m.channel);
      std::string row = std::to_string(m.log_time_ns);
      if (t.schema) {
        std::vector<std::string> values;
        try {
          values = t.schema->decode(m.data, m.size);
        } catch (const std::exception& e) {
          if (t.failures++ == 0) {
            t.first_failure = e.what();
          }
          return;
        }
        if (t.robot_column >= 0) {
          row += "," + values[static_cast<std::size_t>(t.robot_column)];
        }
        for (std::size_t i = 0; i < values.size(); ++i) {
          if (static_cast<long>(i) != t.robot_column) {
            row += "," + cell(values[i]);
          }
        }
      } else if (t.json) {
        row += "," + cell(std::string(reinterpret_cast<const char*>(m.data), m.size));
      } else {
        row += "," + std::to_string(m.size) + "," + hex(m.data, m.size);
      }
      t.out << row << "\n";
      ++t.rows;
    });
    for (const std::string& w : report.warnings) {
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    }
    for (const std::string& e : report.errors) {
      std::fprintf(stderr, "error: %s\n", e.c_str());
    }
    bool failed = false;
    for (auto& [id, t] : tables) {
      t.out.close();
      std::printf("%s: %" PRIu64 " rows\n", t.path.c_str(), t.rows);
      if (t.failures > 0) {
        std::fprintf(stderr, "error: %s: %" PRIu64 " sample(s) not decodable (first: %s)\n",
                     t.path.c_str(), t.failures, t.first_failure.c_str());
        failed = true;
      }
    }
    return failed || !report.ok() ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coop_mcap_csv: %s\n", e.what());
    return 2;
  }
}
