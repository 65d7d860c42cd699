// Helpers shared by the MCAP unit tests: seeded recordings in a temporary directory.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "coop/mcap/reader.hpp"
#include "coop/mcap/writer.hpp"

namespace coop::mcap::testing {

/// A directory under /tmp removed at destruction.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/coop-mcap-test-XXXXXX";
    const char* dir = mkdtemp(tmpl);
    path_ = dir != nullptr ? dir : "/tmp";
  }
  ~TempDir() { std::system(("rm -rf '" + path_ + "'").c_str()); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// What a test wrote, to compare with what the reader returns.
struct Expected {
  std::vector<Message> messages;
  std::vector<std::string> topics;  ///< by channel id
};

/// Writes `count` messages with random channel, payload and increasing log time (seeded) to an
/// open writer with `channels` CDR channels over two schemas plus one JSON channel.
inline Expected write_random(Writer& w, std::uint32_t seed, int count, int channels = 4) {
  Expected e;
  std::mt19937 rng(seed);
  const std::uint16_t s1 = w.add_schema("coop::Imu", "omgidl", "module coop { struct Imu {}; };");
  const std::uint16_t s2 = w.add_schema("coop::TeamEvent", "omgidl", "module coop {};");
  const std::uint16_t js = w.add_schema("coop.TeamEvent", "jsonschema", R"({"type":"object"})");
  for (int c = 0; c < channels; ++c) {
    const std::string topic = "coop/test/" + std::to_string(c);
    w.add_channel(c % 2 == 0 ? s1 : s2, topic, "cdr", {{"qos", "stream"}});
    e.topics.push_back(topic);
  }
  w.add_channel(js, "/coop/team_events", "json");
  e.topics.push_back("/coop/team_events");
  std::uniform_int_distribution<int> channel(0, channels);
  std::uniform_int_distribution<int> size(0, 300);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> step(1, 5'000'000);
  std::uint64_t t = 1'700'000'000'000'000'000ULL;
  for (int i = 0; i < count; ++i) {
    Message m;
    m.channel_id = static_cast<std::uint16_t>(channel(rng));
    m.topic = e.topics[m.channel_id];
    m.sequence = static_cast<std::uint32_t>(i + 1);
    t += static_cast<std::uint64_t>(step(rng));
    m.log_time_ns = t;
    m.publish_time_ns = t - 1000;
    if (m.topic == "/coop/team_events") {
      const std::string text = R"({"kind":"note","target":"t)" + std::to_string(i) + R"("})";
      m.data.assign(text.begin(), text.end());
    } else {
      m.data.resize(static_cast<std::size_t>(size(rng)));
      for (auto& b : m.data) {
        b = static_cast<std::uint8_t>(byte(rng));
      }
    }
    w.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data);
    e.messages.push_back(std::move(m));
  }
  return e;
}

inline bool same_message(const Message& a, const Message& b) {
  return a.channel_id == b.channel_id && a.topic == b.topic && a.sequence == b.sequence &&
         a.log_time_ns == b.log_time_ns && a.publish_time_ns == b.publish_time_ns &&
         a.data == b.data;
}

}  // namespace coop::mcap::testing
