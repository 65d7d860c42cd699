#include "topic_tools.hpp"

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <spdlog/spdlog.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/serialize.hpp"
#include "coop/dds/topics.hpp"
#include "coop/mcap/cdr.hpp"
#include "coop/mcap/omgidl.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/stop.hpp"
#include "topic_graph.hpp"

namespace coop {
const std::map<std::string, std::string>& idl_text();  // embedded by coop_add_idl_library
}

namespace coop::coopctl {

namespace {

namespace fdds = eprosima::fastdds::dds;

/// One received sample, as the tools see it.
struct Arrival {
  std::int64_t recv_ns = 0;
  std::int64_t sent_ns = 0;
  std::uint64_t seq = 0;
  std::string sender;
  std::string instance;               ///< instance handle as text (keyed topics), else empty
  const std::uint8_t* cdr = nullptr;  ///< serialized bytes (only when asked for)
  std::size_t cdr_size = 0;
};
using Sink = std::function<void(const Arrival&)>;

class AnyReader {
 public:
  virtual ~AnyReader() = default;
  virtual int matched() const = 0;
};

std::string handle_text(const fdds::InstanceHandle_t& h) {
  std::string out;
  char buf[4];
  for (std::size_t i = 0; i < 16; ++i) {
    std::snprintf(buf, sizeof(buf), "%02x", static_cast<unsigned>(h.value[i]));
    out += buf;
  }
  return out;
}

template <class T, class PubSub>
class TypedAnyReader : public AnyReader {
 public:
  TypedAnyReader(dds::Participant& p, const dds::TopicDef<T, PubSub>& def, Sink sink,
                 bool want_bytes)
      : sink_(std::move(sink)),
        want_bytes_(want_bytes),
        keyed_(def.info.keyed),
        reader_(
            p, def, [this](const T& s, const fdds::SampleInfo& info) { on_sample(s, info); },
            dds::ReaderOptions::observer()) {}
  int matched() const override { return reader_.matched(); }

 private:
  void on_sample(const T& s, const fdds::SampleInfo& info) {
    Arrival a;
    a.recv_ns = runtime::wall_time_ns();
    a.sent_ns = s.header().wall_time_ns();
    a.seq = s.header().seq();
    a.sender = s.header().sender().to_string();
    if (keyed_) {
      a.instance = handle_text(info.instance_handle);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (want_bytes_) {
      if (!dds::serialize_cdr(type_, s, payload_)) {
        return;
      }
      a.cdr = payload_.data;
      a.cdr_size = payload_.length;
    }
    sink_(a);
  }

  Sink sink_;
  bool want_bytes_;
  bool keyed_;
  std::mutex mutex_;
  PubSub type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
  dds::Reader<T> reader_;  // last: destroyed first
};

std::unique_ptr<AnyReader> make_reader(dds::Participant& p, const std::string& topic, Sink sink,
                                       bool want_bytes) {
#define COOP_ANY_READER(id, name, type, idl, qos, rate, deadline, keyed)             \
  if (topic == name) {                                                               \
    return std::make_unique<TypedAnyReader<::coop::type, ::coop::type##PubSubType>>( \
        p, dds::topics::id, std::move(sink), want_bytes);                            \
  }
  COOP_TOPICS(COOP_ANY_READER)
#undef COOP_ANY_READER
  return nullptr;
}

/// The decoder for a topic, from the IDL embedded in the build (the same text recordings hold).
mcap::CdrSchema schema_for(const dds::TopicInfo& info) {
  return mcap::CdrSchema(mcap::omgidl_schema(std::string(info.idl_file), coop::idl_text()),
                         std::string(info.type_name));
}

std::string csv_cell(const std::string& v) {
  if (v.find_first_of(",\"\n") == std::string::npos) {
    return v;
  }
  std::string out = "\"";
  for (const char c : v) {
    out += c == '"' ? "\"\"" : std::string(1, c);
  }
  return out + "\"";
}

/// Shared plumbing: participant, stop on Ctrl-C / duration, a warning while nobody publishes.
class Session {
 public:
  Session(const TopicToolOptions& o, const std::string& tool)
      : options_(o),
        stopper_(stop_),
        participant_(dds::ParticipantOptions{o.domain, o.profile, "", tool}) {}
  dds::Participant& participant() { return participant_; }
  runtime::StopFlag& stop() { return stop_; }

  /// Runs until a stop request, the duration, or `done()`; `tick()` every `period`.
  void run(const AnyReader& reader, const std::string& topic, std::chrono::milliseconds period,
           const std::function<bool()>& done, const std::function<void()>& tick) {
    const auto start = std::chrono::steady_clock::now();
    bool warned = false;
    auto next = start + period;
    while (!stop_.requested() && !done()) {
      stop_.wait_until(
          std::min(next, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
      const auto now = std::chrono::steady_clock::now();
      if (!warned && reader.matched() == 0 && now - start > std::chrono::seconds(2)) {
        std::fprintf(stderr, "coopctl: no writer of %s on domain %d yet (is a team running?)\n",
                     topic.c_str(), options_.domain);
        warned = true;
      }
      if (options_.duration_s > 0.0 &&
          now - start >= std::chrono::duration<double>(options_.duration_s)) {
        break;
      }
      if (now >= next) {
        next += period;
        tick();
      }
    }
  }

 private:
  TopicToolOptions options_;
  runtime::StopFlag stop_;
  runtime::SignalStopper stopper_;
  dds::Participant participant_;
};

const dds::TopicInfo* find_or_complain(const std::string& topic) {
  const dds::TopicInfo* info = dds::find_topic(topic);
  if (info == nullptr) {
    std::fprintf(stderr, "coopctl: '%s' is not a coop topic (see: coopctl topic list)\n",
                 topic.c_str());
  }
  return info;
}

}  // namespace

int topic_echo(const std::string& topic, const TopicToolOptions& o) {
  const dds::TopicInfo* info = find_or_complain(topic);
  if (info == nullptr) {
    return 2;
  }
  dds::route_fastdds_log_to_spdlog();
  try {
    const mcap::CdrSchema schema = schema_for(*info);
    const auto& columns = schema.columns();
    long robot_column = -1;
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (columns[i] == "robot_id") {
        robot_column = static_cast<long>(i);
      }
    }
    if (o.robot_id >= 0 && robot_column < 0) {
      std::fprintf(stderr, "coopctl: %s has no robot_id field; --robot does not apply\n",
                   topic.c_str());
      return 2;
    }
    Session session(o, "coopctl_echo");
    std::mutex mutex;
    std::uint64_t printed = 0;
    if (o.csv) {
      std::string header = "recv_wall_time_ns";
      for (const auto& c : columns) {
        header += "," + csv_cell(c);
      }
      std::printf("%s\n", header.c_str());
    }
    auto reader = make_reader(
        session.participant(), topic,
        [&](const Arrival& a) {
          std::vector<std::string> values;
          try {
            values = schema.decode(a.cdr, a.cdr_size);
          } catch (const std::exception& e) {
            spdlog::error("{}: sample #{} from {} not decodable: {}", topic, a.seq, a.sender,
                          e.what());
            return;
          }
          if (o.robot_id >= 0 &&
              values[static_cast<std::size_t>(robot_column)] != std::to_string(o.robot_id)) {
            return;
          }
          std::lock_guard<std::mutex> lock(mutex);
          if (o.count > 0 && printed >= o.count) {
            return;
          }
          ++printed;
          if (o.csv) {
            std::string row = std::to_string(a.recv_ns);
            for (const auto& v : values) {
              row += "," + csv_cell(v);
            }
            std::printf("%s\n", row.c_str());
          } else {
            std::printf("--- %s #%" PRIu64 " from %s, latency %.1f us\n", topic.c_str(), a.seq,
                        a.sender.c_str(),
                        a.sent_ns > 0 ? static_cast<double>(a.recv_ns - a.sent_ns) * 1e-3 : 0.0);
            for (std::size_t i = 0; i < columns.size(); ++i) {
              std::printf("%s: %s\n", columns[i].c_str(), values[i].c_str());
            }
          }
          std::fflush(stdout);
        },
        true);
    session.run(
        *reader, topic, std::chrono::milliseconds(200),
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return o.count > 0 && printed >= o.count;
        },
        [] {});
    reader.reset();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl topic echo %s: %s\n", topic.c_str(), e.what());
    return 1;
  }
}

int topic_hz(const std::string& topic, const TopicToolOptions& o) {
  const dds::TopicInfo* info = find_or_complain(topic);
  if (info == nullptr) {
    return 2;
  }
  if (!(o.window_s > 0.0)) {
    std::fprintf(stderr, "coopctl topic hz: --window must be > 0\n");
    return 2;
  }
  dds::route_fastdds_log_to_spdlog();
  try {
    // Keyed topics: one meter per instance, labelled by the robot id of its first sample.
    std::optional<mcap::CdrSchema> schema;
    long label_column = -1;
    if (info->keyed) {
      schema.emplace(schema_for(*info));
      const auto& columns = schema->columns();
      for (std::size_t i = 0; i < columns.size(); ++i) {
        if (columns[i] == "robot_id" || (label_column < 0 && columns[i] == "agent")) {
          label_column = static_cast<long>(i);
        }
      }
    }
    Session session(o, "coopctl_hz");
    std::mutex mutex;
    RateMeter all;
    std::map<std::string, RateMeter> per;      // by instance (keyed topics)
    std::map<std::string, RateMeter> senders;  // by writer's sender name
    std::map<std::string, std::string> label;
    auto reader = make_reader(
        session.participant(), topic,
        [&](const Arrival& a) {
          std::lock_guard<std::mutex> lock(mutex);
          all.add(a.recv_ns, 0);
          if (!a.instance.empty()) {
            if (label.count(a.instance) == 0) {
              std::string name = a.instance.substr(0, 8);
              if (schema && label_column >= 0 && a.cdr != nullptr) {
                try {
                  name = schema->decode(a.cdr, a.cdr_size)[static_cast<std::size_t>(label_column)];
                } catch (const std::exception& e) {
                  spdlog::warn("{}: cannot decode a sample's id: {}", topic, e.what());
                }
              }
              label[a.instance] = name;
            }
            if (o.robot_id >= 0 && label[a.instance] != std::to_string(o.robot_id)) {
              return;
            }
            per[a.instance].add(a.recv_ns, 0);
          }
          // Sequence numbers count per writer (one writer may serve several robots).
          senders[a.sender].add(a.recv_ns, a.seq);
        },
        info->keyed);
    const auto period = std::chrono::milliseconds(static_cast<long>(o.window_s * 1000.0));
    session.run(
        *reader, topic, period, [] { return false; },
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          const RateMeter::Figures f = all.window();
          std::printf("%s: %7.2f Hz  gap min %.2f ms max %.2f ms std %.3f ms  (%" PRIu64
                      " samples in %.1f s, %" PRIu64 " total)\n",
                      topic.c_str(), f.rate_hz, f.min_gap_s * 1e3, f.max_gap_s * 1e3,
                      f.std_gap_s * 1e3, f.samples, o.window_s, all.total());
          for (auto& [key, meter] : per) {
            const RateMeter::Figures k = meter.window();
            std::printf("  robot %-8s %7.2f Hz  gap max %.2f ms\n", label[key].c_str(), k.rate_hz,
                        k.max_gap_s * 1e3);
          }
          for (auto& [sender, meter] : senders) {
            const RateMeter::Figures k = meter.window();
            std::printf("  from %-9s %7.2f Hz  missing by sequence number %" PRIu64 "\n",
                        sender.c_str(), k.rate_hz, k.seq_gaps);
          }
          std::fflush(stdout);
        });
    reader.reset();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl topic hz %s: %s\n", topic.c_str(), e.what());
    return 1;
  }
}

int topic_info(const std::string& topic, const TopicToolOptions& o) {
  dds::route_fastdds_log_to_spdlog();
  try {
    runtime::StopFlag stop;
    runtime::SignalStopper stopper(stop);
    // A participant with no endpoints: discovery still reports every other one's. With a
    // discovery server (profile coop_hosts) it is a super client, which the server tells of
    // every endpoint, not only of those matching its own (it has none).
    dds::ParticipantOptions po{o.domain, o.profile, "", "coopctl_info"};
    po.discovery_super_client = true;
    dds::Participant participant(po);
    const double wait_s = o.duration_s > 0.0 ? o.duration_s : 2.0;
    stop.wait_until(std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(wait_s)));
    const dds::DirectorySnapshot snap = participant.peers().snapshot();
    std::vector<GraphEndpoint> endpoints;
    for (const auto& [guid, e] : snap.remote) {
      const auto who = snap.participants.find(e.participant);
      endpoints.push_back(GraphEndpoint{e.topic, e.type, e.writer,
                                        who == snap.participants.end()
                                            ? "an unnamed participant (" + e.participant + ")"
                                            : dds::describe_peer(who->second),
                                        e.qos});
    }
    const TopicGraph g = topic_graph(std::move(endpoints), topic);
    for (const std::string& line : g.lines) {
      std::printf("%s\n", line.c_str());
    }
    std::printf(
        "%zu topic(s), %zu endpoint(s), %zu mismatch(es), domain %d, after %.1f s of "
        "discovery\n",
        g.topics, g.endpoints, g.mismatches, o.domain, wait_s);
    if (g.endpoints == 0) {
      std::fprintf(stderr,
                   "coopctl topic info: no endpoint%s%s on domain %d (is a team running?)\n",
                   topic.empty() ? "" : " of ", topic.c_str(), o.domain);
      return 1;
    }
    return g.mismatches > 0 ? 4 : 0;
  } catch (const std::exception& e) {
    spdlog::error("coopctl topic info: {}", e.what());
    return 1;
  }
}

}  // namespace coop::coopctl
