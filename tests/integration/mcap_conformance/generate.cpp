// mcap_conformance_gen DIR: writes recordings with coop_mcap for the conformance check against
// the official TypeScript reader:
//   complete.mcap  closed cleanly: chunks, summary, metadata; omgidl, jsonschema and no schema
//   killed.mcap    the writing process SIGKILLed itself with a chunk still open
//   cut.mcap       complete.mcap cut in the middle of a chunk (a copy stopped short)
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "coop/mcap/reader.hpp"
#include "coop/mcap/writer.hpp"

namespace {

constexpr const char* kIdl = R"(module coop {
  struct Header {
    double sim_time_s;
    long long wall_time_ns;
    unsigned long long seq;
    string<32> sender;
  };
  struct Altimeter {
    Header header;
    double height_m;
  };
};
)";

template <class T>
void put(std::vector<std::uint8_t>& out, T v) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));  // little-endian host, as CDR_LE
  out.insert(out.end(), raw, raw + sizeof(T));
}

/// A coop::Altimeter sample of kIdl in plain little-endian CDR (all members already aligned).
std::vector<std::uint8_t> altimeter_cdr(std::uint64_t seq, std::uint64_t wall_ns, double height) {
  std::vector<std::uint8_t> out = {0x00, 0x01, 0x00, 0x00};
  put(out, static_cast<double>(seq) * 0.01);
  put(out, static_cast<std::int64_t>(wall_ns));
  put(out, seq);
  put(out, std::uint32_t{4});
  out.insert(out.end(), {'g', 'e', 'n', '\0'});
  put(out, height);
  return out;
}

void write_messages(coop::mcap::Writer& w, int count) {
  const std::uint16_t idl = w.add_schema("coop::Altimeter", "omgidl", kIdl);
  const std::uint16_t json = w.add_schema(
      "coop.TeamEvent", "jsonschema",
      R"({"type":"object","properties":{"kind":{"type":"string"},"target":{"type":"string"}}})");
  const std::uint16_t alt = w.add_channel(idl, "coop/uav/altimeter", "cdr", {{"qos", "stream"}});
  const std::uint16_t alt2 = w.add_channel(idl, "coop/uav/altimeter_b", "cdr");
  const std::uint16_t events = w.add_channel(json, "/coop/team_events", "json");
  const std::uint16_t raw = w.add_channel(0, "coop/raw", "x-coop-raw");
  std::mt19937 rng(2024);
  std::uint64_t t = 1'700'000'000'123'456'789ULL;  // beyond 2^53: times must stay exact
  for (int i = 0; i < count; ++i) {
    t += 1'000'000 + rng() % 1'000'000;
    std::vector<std::uint8_t> data;
    std::uint16_t channel = alt;
    switch (i % 7) {
      case 3: {
        channel = events;
        const std::string text =
            R"({"kind":"note","target":"gen","seq":)" + std::to_string(i) + "}";
        data.assign(text.begin(), text.end());
        break;
      }
      case 5:
        channel = raw;
        data.assign(rng() % 5, 0xAB);  // empty payloads too
        break;
      default:
        channel = (i % 2 == 0) ? alt : alt2;
        data = altimeter_cdr(static_cast<std::uint64_t>(i + 1), t,
                             1.0 + static_cast<double>(rng() % 1000) / 1000.0);
    }
    w.write(channel, static_cast<std::uint32_t>(i + 1), t, t - 250'000, data);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: mcap_conformance_gen DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  coop::mcap::WriterOptions options;
  options.chunk_size_bytes = 4096;
  {
    coop::mcap::Writer w(dir + "/complete.mcap", options);
    write_messages(w, 700);
    w.add_metadata("coop_run", {{"scenario", "conformance"}, {"seed", "2024"}});
    w.close();
  }
  const pid_t child = fork();
  if (child == 0) {
    coop::mcap::Writer w(dir + "/killed.mcap", options);
    write_messages(w, 450);
    raise(SIGKILL);
    _exit(0);
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFSIGNALED(status) || WTERMSIG(status) != SIGKILL) {
    std::fprintf(stderr, "the writing child was not killed\n");
    return 1;
  }
  std::ifstream in(dir + "/complete.mcap", std::ios::binary);
  std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::vector<std::uint8_t> as_bytes(bytes.begin(), bytes.end());
  const coop::mcap::Reader reader = coop::mcap::Reader::from_bytes(as_bytes);
  const auto& chunks = reader.chunk_indexes();
  if (chunks.size() < 3) {
    std::fprintf(stderr, "expected several chunks\n");
    return 1;
  }
  const auto& c = chunks[chunks.size() / 2];
  std::ofstream out(dir + "/cut.mcap", std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(c.chunk_start_offset + c.chunk_length / 2));
  std::printf("wrote %s/{complete,killed,cut}.mcap\n", dir.c_str());
  return 0;
}
