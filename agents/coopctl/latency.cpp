#include "latency.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/topics.hpp"
#include "coop/mcap/reader.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "ping.hpp"

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;
using latency::SampleStamp;

template <class T, class = void>
struct HasRobotId : std::false_type {};
template <class T>
struct HasRobotId<T, std::void_t<decltype(std::declval<const T&>().robot_id())>> : std::true_type {
};
template <class T, class = void>
struct HasAgent : std::false_type {};
template <class T>
struct HasAgent<T, std::void_t<decltype(std::declval<const T&>().agent())>> : std::true_type {};

/// The stamps of a sample's header and, for a keyed topic, its key as text.
template <class T>
void stamp_of(const T& sample, bool keyed, SampleStamp& out) {
  const auto& h = sample.header();
  out.sender = h.sender().to_string();
  out.seq = h.seq();
  out.sent_ns = h.wall_time_ns();
  out.origin_ns = h.origin().wall_time_ns();
  out.origin_sender = h.origin().sender().to_string();
  out.origin_seq = h.origin().seq();
  out.key.clear();
  if (keyed) {
    if constexpr (HasRobotId<T>::value) {
      out.key = std::to_string(sample.robot_id());
    } else if constexpr (HasAgent<T>::value) {
      out.key = sample.agent().to_string();
    }
  }
}

/// The topics of the table, in table order: the report lists them so.
std::vector<std::string> table_order() {
  std::vector<std::string> out;
  for (const auto& t : dds::all_topics()) {
    out.emplace_back(t.name);
  }
  return out;
}

/// Every topic with a deadline (the table's, under the team's QoS settings) is judged by it.
void set_deadlines(latency::Collector& collector, const runtime::QosSettings& qos) {
  for (const auto& t : dds::all_topics()) {
    const double deadline_s = runtime::effective_deadline_s(t.deadline_s, qos);
    if (deadline_s > 0.0) {
      collector.set_deadline_us(std::string(t.name), deadline_s * 1e6);
    }
  }
}

// ----------------------------------------------------------------------------------- recording

/// Decodes one recorded topic's CDR samples with the topic's generated type.
class Decoder {
 public:
  virtual ~Decoder() = default;
  /// False if the bytes do not decode as this type.
  virtual bool decode(const std::uint8_t* data, std::size_t size, SampleStamp& out) = 0;
  virtual const char* type_name() const = 0;
};

template <class T, class PubSub>
class TypedDecoder : public Decoder {
 public:
  TypedDecoder(const char* type_name, bool keyed) : type_name_(type_name), keyed_(keyed) {}
  bool decode(const std::uint8_t* data, std::size_t size, SampleStamp& out) override {
    if (size > payload_.max_size) {
      payload_.reserve(static_cast<std::uint32_t>(size));
    }
    std::memcpy(payload_.data, data, size);
    payload_.length = static_cast<std::uint32_t>(size);
    payload_.pos = 0;
    if (!type_.deserialize(&payload_, &sample_)) {
      return false;
    }
    stamp_of(sample_, keyed_, out);
    return true;
  }
  const char* type_name() const override { return type_name_; }

 private:
  const char* type_name_;
  bool keyed_;
  PubSub type_;
  T sample_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_{1024};
};

std::map<std::string, std::unique_ptr<Decoder>> table_decoders() {
  std::map<std::string, std::unique_ptr<Decoder>> out;
#define COOP_LATENCY_DECODER(id, name, type, idl, qos, rate, deadline, keyed)         \
  out[name] = std::make_unique<TypedDecoder<::coop::type, ::coop::type##PubSubType>>( \
      "coop::" #type, keyed);
  COOP_TOPICS(COOP_LATENCY_DECODER)
#undef COOP_LATENCY_DECODER
  return out;
}

// ---------------------------------------------------------------------------------------- live

class LiveTap {
 public:
  virtual ~LiveTap() = default;
  virtual int matched() const = 0;
};

struct LiveSink {
  std::mutex mutex;
  latency::Collector collector{table_order()};
};

template <class T, class PubSub>
class TypedLiveTap : public LiveTap {
 public:
  TypedLiveTap(dds::Participant& participant, const dds::TopicDef<T, PubSub>& def, LiveSink& sink)
      : topic_(def.info.name),
        keyed_(def.info.keyed),
        sink_(sink),
        reader_(
            participant, def,
            [this](const T& sample, const eprosima::fastdds::dds::SampleInfo&) {
              SampleStamp s;
              s.received_ns = runtime::wall_time_ns();
              stamp_of(sample, keyed_, s);
              std::lock_guard<std::mutex> lock(sink_.mutex);
              sink_.collector.add(topic_, s);
            },
            live_options()) {}
  int matched() const override { return reader_.matched(); }
  /// An observer that takes no history: a lockstep team's writers are transient local, and
  /// the samples they wrote before this tool joined were not deliveries to measure.
  static dds::ReaderOptions live_options() {
    dds::ReaderOptions o = dds::ReaderOptions::observer();
    o.late_history = false;
    return o;
  }

 private:
  std::string topic_;
  bool keyed_;
  LiveSink& sink_;
  dds::Reader<T> reader_;  // last: destroyed first, before what its callback uses
};

std::vector<std::unique_ptr<LiveTap>> live_taps(dds::Participant& participant, LiveSink& sink) {
  std::vector<std::unique_ptr<LiveTap>> taps;
#define COOP_LATENCY_TAP(id, name, type, idl, qos, rate, deadline, keyed)                \
  taps.push_back(std::make_unique<TypedLiveTap<::coop::type, ::coop::type##PubSubType>>( \
      participant, dds::topics::id, sink));
  COOP_TOPICS(COOP_LATENCY_TAP)
#undef COOP_LATENCY_TAP
  return taps;
}

}  // namespace

latency::Report latency_from_mcap(const std::string& path, const runtime::QosSettings& qos,
                                  const LogWindow& window, latency::Report* whole) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw std::runtime_error("'" + path + "': " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw std::runtime_error("'" + path + "' is not a regular file");
  }
  mcap::Reader reader = mcap::Reader::open(path);
  auto decoders = table_decoders();
  const runtime::QosSettings settings = runtime::resolve_qos_settings(qos);
  latency::Collector collector(table_order());
  set_deadlines(collector, settings);
  std::optional<latency::Collector> all;  // the whole recording, for `whole`
  if (whole != nullptr) {
    all.emplace(table_order());
    set_deadlines(*all, settings);
  }
  std::map<std::uint16_t, Decoder*> by_channel;
  std::map<std::string, std::uint64_t> unknown;    // topic -> messages skipped
  std::map<std::string, std::uint64_t> undecoded;  // topic -> messages that did not decode
  std::map<std::string, std::string> wrong_type;   // topic -> recorded schema name
  std::uint64_t no_time = 0;
  // The window in log time; its relative bounds (from_s, to_s) start at the first message. A
  // bound is applied only when set, so a message logged a moment before the first one (two
  // reader threads of the recorder) still counts in a whole-file report.
  std::uint64_t from_ns = window.from_ns;
  std::uint64_t to_ns = window.to_ns;
  bool first_seen = false;
  SampleStamp s;
  const mcap::ScanReport scan = reader.scan([&](const mcap::MessageView& m) {
    if (!first_seen) {
      first_seen = true;
      if (window.from_s > 0.0) {
        from_ns =
            std::max(from_ns, m.log_time_ns + static_cast<std::uint64_t>(window.from_s * 1e9));
      }
      if (std::isfinite(window.to_s)) {
        to_ns = std::min(to_ns, m.log_time_ns + static_cast<std::uint64_t>(window.to_s * 1e9));
      }
    }
    auto it = by_channel.find(m.channel->id);
    if (it == by_channel.end()) {
      Decoder* d = nullptr;
      const auto found = decoders.find(m.channel->topic);
      if (found != decoders.end()) {
        const auto schema = reader.schemas().find(m.channel->schema_id);
        const std::string recorded =
            schema != reader.schemas().end() ? schema->second.name : std::string();
        if (recorded.empty() || recorded == found->second->type_name()) {
          d = found->second.get();
        } else {
          wrong_type[m.channel->topic] = recorded;
        }
      }
      it = by_channel.emplace(m.channel->id, d).first;
    }
    if (it->second == nullptr) {
      ++unknown[m.channel->topic];
      return;
    }
    if (!it->second->decode(m.data, m.size, s)) {
      ++undecoded[m.channel->topic];
      return;
    }
    if (s.sent_ns == 0) {
      ++no_time;  // never published through coop::dds::Writer: no header stamps
      return;
    }
    s.received_ns = static_cast<std::int64_t>(m.log_time_ns);
    if (all) {
      all->add(m.channel->topic, s);
    }
    if (m.log_time_ns >= from_ns && m.log_time_ns <= to_ns) {
      collector.add(m.channel->topic, s);
    }
  });
  latency::Report report = collector.report();
  report.source = path;
  report.mode = "recording";
  if (scan.truncated) {
    report.notes.push_back(
        "unfinished recording (recorder killed?): read to the last complete "
        "record, " +
        std::to_string(scan.skipped_bytes) + " byte(s) of tail skipped");
  }
  for (const auto& w : scan.warnings) {
    report.notes.push_back(w);
  }
  for (const auto& e : scan.errors) {
    report.notes.push_back("error: " + e);
  }
  for (const auto& [topic, n] : unknown) {
    const auto w = wrong_type.find(topic);
    report.notes.push_back(std::to_string(n) + " message(s) on '" + topic + "' skipped: " +
                           (w != wrong_type.end()
                                ? "recorded type " + w->second + " is not the table's"
                                : std::string("not a topic of the table")));
  }
  for (const auto& [topic, n] : undecoded) {
    report.notes.push_back(std::to_string(n) + " message(s) on '" + topic +
                           "' did not decode as the table's type");
  }
  if (no_time > 0) {
    report.notes.push_back(std::to_string(no_time) +
                           " message(s) without a header wall time skipped");
  }
  if (whole != nullptr) {
    *whole = all->report();
    whole->source = report.source;
    whole->mode = report.mode;
    whole->notes = report.notes;
  }
  return report;
}

latency::Report latency_live(const LiveLatencyOptions& o) {
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  dds::route_fastdds_log_to_spdlog();
  dds::Participant participant(dds::ParticipantOptions{o.domain, o.profile, "", "coopctl_latency"});
  if (o.time_mode == "lockstep") {
    participant.set_endpoint_profile_suffix("_lockstep");
  }
  if (!o.qos.empty()) {
    participant.set_qos_settings(runtime::parse_qos_settings(o.qos));
  }
  LiveSink sink;
  set_deadlines(sink.collector, participant.qos_settings());
  {
    const auto taps = live_taps(participant, sink);
    spdlog::info("listening to {} topics on domain {} for {:.1f} s ({} QoS); Ctrl-C stops early",
                 taps.size(), o.domain, o.duration_s, o.time_mode);
    const auto start = std::chrono::steady_clock::now();
    const auto end = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(o.duration_s));
    auto next = start + std::chrono::seconds(1);
    while (!stop.requested() && std::chrono::steady_clock::now() < end) {
      stop.wait_until(std::min(next, end));
      if (std::chrono::steady_clock::now() >= next) {
        next += std::chrono::seconds(1);
        int writers = 0;
        for (const auto& t : taps) {
          writers += t->matched();
        }
        std::uint64_t n = 0;
        {
          std::lock_guard<std::mutex> lock(sink.mutex);
          n = sink.collector.samples();
        }
        std::printf("[latency] %5.1f s  %llu samples  %d matched writer(s)\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                    static_cast<unsigned long long>(n), writers);
        std::fflush(stdout);
      }
    }
  }  // readers gone: no callback runs past here
  latency::Report report = sink.collector.report();
  report.source = "live, domain " + std::to_string(o.domain);
  report.mode = "live";
  if (report.samples == 0) {
    report.notes.push_back("no sample received: is a team running on domain " +
                           std::to_string(o.domain) + " (and --time-mode " + o.time_mode +
                           " matching its QoS)?");
  }
  return report;
}

int latency_command(int argc, char** argv) {
  runtime::setup_logging("coopctl", spdlog::level::info);
  LiveLatencyOptions live;
  bool is_live = false;
  std::string json_path;
  runtime::OptionParser parser("coopctl latency RUN_DIR|FILE.mcap | --live",
                               "Per-topic hop latency, jitter, losses and end-to-end latency "
                               "along the control chain.");
  parser.add("json", "also write the figures to this JSON file", &json_path);
  parser.add_flag("live", "measure a running team instead of a recording", &is_live);
  parser.add("domain", "--live: DDS domain of the team", &live.domain);
  double duration_s = -1.0;  // per mode: --live 10 s, --pong until Ctrl-C
  parser.add("duration", "--live: how long to listen, s (default 10); --pong: how long to echo",
             &duration_s);
  parser.add("time-mode", "--live: realtime | lockstep (the team's QoS variant)", &live.time_mode);
  parser.add("profile", "--live, --ping, --pong: participant profile", &live.profile);
  parser.add("qos",
             "--live, --ping, --pong: endpoint QoS settings, as the agents' --qos (default "
             "$COOP_QOS)",
             &live.qos);
  PingOptions ping;
  bool is_ping = false;
  bool is_pong = false;
  parser.add_flag("ping", "round trip: send pings to a `coopctl latency --pong`, print RTT",
                  &is_ping);
  parser.add_flag("pong", "round trip: echo every ping until Ctrl-C (or --duration)", &is_pong);
  parser.add("rate", "--ping: pings per second", &ping.rate_hz);
  parser.add("count", "--ping: pings measured", &ping.count);
  parser.add("payload", "--ping: serialized ping size, bytes", &ping.payload_bytes);
  parser.add("wait", "--ping: longest wait for a pong, s", &ping.wait_s);
  LogWindow window;
  parser.add("from", "recording: count only messages logged this long after its first, s",
             &window.from_s);
  parser.add("to", "recording: ... and at most this long after it, s (inf: to the end)",
             &window.to_s);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl latency")) {
    return *rc;
  }
  try {
    runtime::parse_qos_settings(live.qos);
  } catch (const runtime::QosSettingsError& e) {
    std::fprintf(stderr, "coopctl latency: error: --qos: %s\n", e.what());
    return 2;
  }
  if (!(window.from_s >= 0.0) || !(window.to_s > window.from_s)) {
    std::fprintf(stderr, "coopctl latency: error: --from must be >= 0 and --to greater than it\n");
    return 2;
  }
  if ((is_live || is_ping || is_pong) && (window.from_s > 0.0 || std::isfinite(window.to_s))) {
    std::fprintf(stderr, "coopctl latency: error: --from and --to apply to a recording\n");
    return 2;
  }
  if (is_ping || is_pong) {
    if (is_ping == is_pong || is_live || !parser.positional().empty()) {
      std::fprintf(stderr,
                   "usage: coopctl latency --ping [--rate HZ] [--count K] [--payload B] [--qos Q] "
                   "[--domain D] [--json FILE]\n       coopctl latency --pong [--qos Q] [--domain "
                   "D] [--duration S]\n");
      return 2;
    }
    ping.domain = live.domain;
    ping.profile = live.profile;
    ping.qos = live.qos;
    ping.json_path = json_path;
    ping.duration_s = duration_s > 0.0 ? duration_s : 0.0;
    return is_ping ? ping_command(ping) : pong_command(ping);
  }
  if (duration_s >= 0.0) live.duration_s = duration_s;
  if (is_live != parser.positional().empty()) {
    std::fprintf(stderr,
                 "usage: coopctl latency RUN_DIR|FILE.mcap [--json FILE]\n"
                 "       coopctl latency --live [--domain D] [--duration S] "
                 "[--time-mode realtime|lockstep] [--json FILE]\n");
    return 2;
  }
  if (is_live && (live.time_mode != "realtime" && live.time_mode != "lockstep")) {
    std::fprintf(stderr, "coopctl latency: error: --time-mode: '%s' is not realtime|lockstep\n",
                 live.time_mode.c_str());
    return 2;
  }
  if (is_live && !(live.duration_s > 0.0)) {
    std::fprintf(stderr, "coopctl latency: error: --duration must be > 0\n");
    return 2;
  }
  latency::Report report;
  std::string path;
  try {
    if (is_live) {
      report = latency_live(live);
    } else {
      const std::string target = parser.positional()[0];
      path = fs::is_directory(target) ? (fs::path(target) / "recording.mcap").string() : target;
      report = latency_from_mcap(path, {}, window);
    }
  } catch (const std::exception& e) {
    spdlog::error("coopctl latency: {}{}", is_live ? "" : "cannot read the recording: ", e.what());
    return 1;
  }
  std::fputs(latency::format_table(report).c_str(), stdout);
  std::fflush(stdout);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << latency::to_json(report);
    out.close();
    if (!out) {
      spdlog::error("coopctl latency: cannot write '{}'", json_path);
      return 1;
    }
    std::printf("figures written to %s\n", json_path.c_str());
  }
  if (report.samples == 0) {
    spdlog::error("coopctl latency: no sample with a coop header in {}",
                  is_live ? report.source : path);
    return 1;
  }
  return 0;
}

}  // namespace coop::coopctl
