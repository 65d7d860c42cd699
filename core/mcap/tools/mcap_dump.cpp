// coop_mcap_dump FILE [--first N] [--json] [--no-crc]: prints an MCAP file's state (finished or
// unfinished, skipped tail, CRC problems), its channels with message counts, and its first
// messages. --json prints the same as one JSON object (every message unless --first is given),
// with times as strings (nanoseconds do not fit a JavaScript number) and payloads in hex.
// Exit code: 0 readable without errors (an unfinished file included), 1 errors found, 2 bad
// command line or unreadable file.
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "coop/mcap/reader.hpp"

namespace {

void usage() {
  std::fprintf(stderr, "usage: coop_mcap_dump FILE [--first N] [--json] [--no-crc]\n");
}

std::string hex(const std::uint8_t* data, std::size_t size) {
  static const char* kDigits = "0123456789abcdef";
  std::string out;
  out.reserve(size * 2);
  for (std::size_t i = 0; i < size; ++i) {
    out += kDigits[data[i] >> 4];
    out += kDigits[data[i] & 15];
  }
  return out;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string json_list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) {
    out += (i ? "," : "") + json_string(items[i]);
  }
  return out + "]";
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  long first = -1;
  bool json = false;
  coop::mcap::ReadOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      json = true;
    } else if (a == "--no-crc") {
      options.validate_crcs = false;
    } else if (a == "--first" && i + 1 < argc) {
      char* end = nullptr;
      first = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || first < 0) {
        usage();
        return 2;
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
  if (path.empty()) {
    usage();
    return 2;
  }
  if (first < 0) {
    first = json ? -1 : 10;
  }
  try {
    coop::mcap::Reader reader = coop::mcap::Reader::open(path, options);
    std::vector<std::string> lines;
    long shown = 0;
    const coop::mcap::ScanReport report = reader.scan([&](const coop::mcap::MessageView& m) {
      if (first >= 0 && shown >= first) {
        return;
      }
      ++shown;
      char buf[160];
      if (json) {
        std::snprintf(buf, sizeof buf,
                      "{\"channel_id\":%u,\"sequence\":%" PRIu32 ",\"log_time\":\"%" PRIu64
                      "\",\"publish_time\":\"%" PRIu64 "\",\"topic\":",
                      m.channel->id, m.sequence, m.log_time_ns, m.publish_time_ns);
        lines.push_back(std::string(buf) + json_string(m.channel->topic) + ",\"data\":\"" +
                        hex(m.data, m.size) + "\"}");
      } else {
        std::snprintf(buf, sizeof buf, "  %19" PRIu64 "  %-28s %8" PRIu32 " %6zu  ", m.log_time_ns,
                      m.channel->topic.c_str(), m.sequence, m.size);
        lines.push_back(std::string(buf) + hex(m.data, m.size < 24 ? m.size : 24) +
                        (m.size > 24 ? "..." : ""));
      }
    });
    const auto& st = report.statistics;
    if (json) {
      std::printf("{\"file\":%s,\"size\":%" PRIu64 ",\"profile\":%s,\"library\":%s,",
                  json_string(path).c_str(), reader.size(),
                  json_string(reader.header().profile).c_str(),
                  json_string(reader.header().library).c_str());
      std::printf("\"finished\":%s,\"has_summary\":%s,\"truncated\":%s,\"tail_offset\":%" PRIu64
                  ",\"skipped_bytes\":%" PRIu64 ",\"recovered_messages\":%" PRIu64
                  ",\"message_count\":%" PRIu64 ",\"chunk_count\":%u,",
                  report.finished ? "true" : "false", reader.has_summary() ? "true" : "false",
                  report.truncated ? "true" : "false", report.tail_offset, report.skipped_bytes,
                  report.recovered_messages, st.message_count, st.chunk_count);
      std::printf("\"warnings\":%s,\"errors\":%s,\"schemas\":[", json_list(report.warnings).c_str(),
                  json_list(report.errors).c_str());
      bool comma = false;
      for (const auto& [id, s] : reader.schemas()) {
        std::printf("%s{\"id\":%u,\"name\":%s,\"encoding\":%s,\"data_length\":%zu}",
                    comma ? "," : "", id, json_string(s.name).c_str(),
                    json_string(s.encoding).c_str(), s.data.size());
        comma = true;
      }
      std::printf("],\"channels\":[");
      comma = false;
      for (const auto& [id, c] : reader.channels()) {
        const auto n = st.channel_message_counts.find(id);
        std::printf(
            "%s{\"id\":%u,\"topic\":%s,\"message_encoding\":%s,\"schema_id\":%u,"
            "\"count\":%" PRIu64 "}",
            comma ? "," : "", id, json_string(c.topic).c_str(),
            json_string(c.message_encoding).c_str(), c.schema_id,
            n == st.channel_message_counts.end() ? 0 : n->second);
        comma = true;
      }
      std::printf("],\"messages\":[");
      for (std::size_t i = 0; i < lines.size(); ++i) {
        std::printf("%s%s", i ? ",\n" : "\n", lines[i].c_str());
      }
      std::printf("]}\n");
      return report.ok() ? 0 : 1;
    }

    std::printf("%s: %" PRIu64 " bytes, profile '%s', library '%s'\n", path.c_str(), reader.size(),
                reader.header().profile.c_str(), reader.header().library.c_str());
    if (report.finished) {
      std::printf("state: finished%s\n",
                  reader.has_summary() ? ", summary valid" : ", no summary section");
    } else {
      std::printf("state: UNFINISHED (writer did not close the file); %" PRIu64
                  " byte tail skipped at offset %" PRIu64 ", %" PRIu64
                  " message(s) recovered from an open chunk\n",
                  report.skipped_bytes, report.tail_offset, report.recovered_messages);
    }
    for (const std::string& w : report.warnings) {
      std::printf("warning: %s\n", w.c_str());
    }
    for (const std::string& e : report.errors) {
      std::printf("error: %s\n", e.c_str());
    }
    const double span_s =
        st.message_count > 0
            ? static_cast<double>(st.message_end_time - st.message_start_time) * 1e-9
            : 0.0;
    std::printf("%zu schema(s), %zu channel(s), %" PRIu64 " message(s) in %u chunk(s), %.3f s\n",
                reader.schemas().size(), reader.channels().size(), st.message_count, st.chunk_count,
                span_s);
    std::printf("  %4s  %-28s %-8s %-28s %10s\n", "id", "topic", "encoding", "schema", "messages");
    for (const auto& [id, c] : reader.channels()) {
      const auto s = reader.schemas().find(c.schema_id);
      const auto n = st.channel_message_counts.find(id);
      std::printf("  %4u  %-28s %-8s %-28s %10" PRIu64 "\n", id, c.topic.c_str(),
                  c.message_encoding.c_str(),
                  s == reader.schemas().end() ? "-" : s->second.name.c_str(),
                  n == st.channel_message_counts.end() ? 0 : n->second);
    }
    if (!lines.empty()) {
      std::printf("first %zu message(s):\n  %19s  %-28s %8s %6s  %s\n", lines.size(), "log_time_ns",
                  "topic", "seq", "bytes", "data");
      for (const std::string& l : lines) {
        std::printf("%s\n", l.c_str());
      }
    }
    return report.ok() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coop_mcap_dump: %s\n", e.what());
    return 2;
  }
}
