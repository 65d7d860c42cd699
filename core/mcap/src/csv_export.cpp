#include "coop/mcap/csv_export.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>

#include "coop/mcap/cdr.hpp"
#include "coop/mcap/reader.hpp"

namespace coop::mcap {

namespace {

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

std::string hex(const std::uint8_t* data, std::size_t size) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  out.reserve(2 * size);
  for (std::size_t i = 0; i < size; ++i) {
    out += kDigits[data[i] >> 4];
    out += kDigits[data[i] & 15];
  }
  return out;
}

/// The CSV of one channel while it is being written.
struct Table {
  std::ofstream out;
  CsvFile file;
  std::unique_ptr<CdrSchema> schema;  ///< null: not decodable CDR
  bool json = false;
  long robot_column = -1;  ///< index of robot_id among the schema columns
};

}  // namespace

bool CsvExport::ok() const {
  if (!errors.empty()) {
    return false;
  }
  for (const CsvFile& f : files) {
    if (f.undecodable > 0) {
      return false;
    }
  }
  return true;
}

std::string csv_file_name(const std::string& topic) {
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

CsvExport export_csv(const std::string& mcap_path, const std::string& dir,
                     const std::set<std::string>& topics) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error("cannot create " + dir + ": " + ec.message());
  }
  Reader reader = Reader::open(mcap_path);
  CsvExport result;
  std::map<std::uint16_t, Table> tables;
  const auto table_for = [&](const Channel& c) -> Table& {
    auto it = tables.find(c.id);
    if (it != tables.end()) {
      return it->second;
    }
    Table& t = tables[c.id];
    t.file.topic = c.topic;
    t.file.path = dir + "/" + csv_file_name(c.topic);
    t.out.open(t.file.path);
    if (!t.out) {
      throw std::runtime_error("cannot write " + t.file.path);
    }
    const auto s = reader.schemas().find(c.schema_id);
    std::string header = "log_time_ns";
    if (c.message_encoding == "cdr" && s != reader.schemas().end() &&
        s->second.encoding == "omgidl") {
      try {
        t.schema = std::make_unique<CdrSchema>(s->second.data, s->second.name);
      } catch (const std::exception& e) {
        result.warnings.push_back(c.topic + ": schema " + s->second.name + " not decodable (" +
                                  e.what() + "); writing hex");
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
  const ScanReport report = reader.scan([&](const MessageView& m) {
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
        if (t.file.undecodable++ == 0) {
          t.file.first_failure = e.what();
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
    ++t.file.rows;
  });
  result.warnings.insert(result.warnings.end(), report.warnings.begin(), report.warnings.end());
  result.errors = report.errors;
  for (auto& [id, t] : tables) {
    t.out.close();
    if (!t.out) {
      throw std::runtime_error("cannot finish " + t.file.path);
    }
    result.files.push_back(t.file);
  }
  return result;
}

}  // namespace coop::mcap
