#include "ping.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "bench_stats.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/qos_settings.hpp"
#include "coop/runtime/stop.hpp"
#include "latency_stats.hpp"
#include "sensorsPubSubTypes.h"

namespace coop::coopctl {
namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using PingTopic = dds::TopicDef<LaserScan, LaserScanPubSubType>;

constexpr const char* kPingTopic = "coop/latency/ping";
constexpr const char* kPongTopic = "coop/latency/pong";
constexpr const char* kPongName = "coopctl_pong";

/// A topic outside the table, shaped like the table's periodic ones (endpoint profile stream).
PingTopic ping_topic(const char* name, double rate_hz) {
  return PingTopic{{name, "coop::LaserScan", "sensors.idl", "stream", rate_hz, 0.0, true}};
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

std::uint32_t serialized_size(LaserScan& s) {
  LaserScanPubSubType type;
  return type.getSerializedSizeProvider(&s)();
}

/// A ping of at least `bytes` serialized bytes as the Writer stamps it (header strings set);
/// `*size` receives that size.
LaserScan make_ping(const std::string& sender, std::uint32_t key, unsigned bytes,
                    std::uint32_t* size) {
  LaserScan s;
  s.header().sender(sender);
  s.header().origin().sender(sender);
  s.header().wall_time_ns(1);
  s.header().seq(1);
  s.robot_id(key);
  s.angle_increment_rad(0.0174533f);
  s.range_max_m(4.0f);
  while (s.ranges_m().size() < kMaxLaserRays && serialized_size(s) < bytes) {
    s.ranges_m().push_back(1.5f);
  }
  *size = serialized_size(s);
  s.header().wall_time_ns(0);
  s.header().seq(0);
  s.header().origin(Origin{});
  return s;
}

dds::Participant make_participant(const PingOptions& o, const std::string& name) {
  return dds::Participant(dds::ParticipantOptions{o.domain, o.profile, "", name});
}

/// Send times of the measured pings and the round trips of their echoes.
class Rtts {
 public:
  void arm(std::uint64_t first_seq, std::size_t n) {
    std::lock_guard<std::mutex> lock(mutex_);
    first_ = first_seq;
    sent_.assign(n, 0);
    rtt_.assign(n, -1);
  }
  void sent(std::uint64_t seq, std::int64_t t) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (seq >= first_ && seq - first_ < sent_.size()) sent_[seq - first_] = t;
  }
  void echo(std::uint64_t seq, std::int64_t t, const std::string& from) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++echoes_;
    pong_ = from;
    if (seq >= first_ && seq - first_ < sent_.size()) {
      const std::size_t i = seq - first_;
      if (sent_[i] != 0 && rtt_[i] < 0) {
        rtt_[i] = t - sent_[i];
        ++received_;
        max_rtt_ = std::max(max_rtt_, rtt_[i]);
      }
    }
  }
  std::uint64_t echoes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return echoes_;
  }
  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  std::int64_t max_rtt_ns() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return max_rtt_;
  }
  std::string pong() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pong_;
  }
  std::vector<double> rtt_us() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<double> out;
    for (std::int64_t v : rtt_) {
      if (v >= 0) out.push_back(static_cast<double>(v) / 1e3);
    }
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::uint64_t first_ = 0;
  std::vector<std::int64_t> sent_;
  std::vector<std::int64_t> rtt_;
  std::uint64_t echoes_ = 0;
  std::uint64_t received_ = 0;
  std::int64_t max_rtt_ = 0;
  std::string pong_;
};

std::string row(const char* what, std::uint64_t n, std::uint64_t lost,
                const latency::Distribution& d) {
  char line[160];
  std::snprintf(line, sizeof(line), "  %-6s %8llu %6llu | %9.1f %9.1f %9.1f %9.1f\n", what,
                static_cast<unsigned long long>(n), static_cast<unsigned long long>(lost), d.p50,
                d.p90, d.p99, d.max);
  return line;
}

}  // namespace

int ping_command(const PingOptions& o) {
  if (!(o.rate_hz >= 1.0 && o.rate_hz <= 20000.0) || o.count == 0 || o.count > 10000000 ||
      o.payload_bytes > 2000 || !(o.wait_s > 0.0)) {
    std::fprintf(stderr,
                 "coopctl latency --ping: error: --rate must be 1..20000 Hz, --count > 0, "
                 "--payload <= 2000 B (the ping is a bounded LaserScan), --wait > 0\n");
    return 2;
  }
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  dds::route_fastdds_log_to_spdlog();
  const std::string name = "coopctl_ping_" + std::to_string(getpid());
  Rtts rtts;
  try {
    dds::Participant participant = make_participant(o, name);
    if (!o.qos.empty()) participant.set_qos_settings(runtime::parse_qos_settings(o.qos));
    const runtime::QosSettings qos = participant.qos_settings();
    std::uint32_t bytes = 0;
    LaserScan ping = make_ping(name, static_cast<std::uint32_t>(getpid()), o.payload_bytes, &bytes);
    dds::Writer<LaserScan> writer(participant, ping_topic(kPingTopic, o.rate_hz));
    dds::Reader<LaserScan> reader(participant, ping_topic(kPongTopic, o.rate_hz),
                                  [&](const LaserScan& s, const fdds::SampleInfo&) {
                                    const std::int64_t t = now_ns();
                                    if (s.header().origin().sender().to_string() == name) {
                                      rtts.echo(s.header().origin().seq(), t,
                                                s.header().sender().to_string());
                                    }
                                  });
    const auto send = [&](bool measured) {
      if (measured) rtts.sent(writer.seq() + 1, now_ns());
      ping.header().origin(Origin{});  // a fresh sample: its own origin
      writer.write(ping);
    };
    spdlog::info("ping: waiting for a pong on domain {} (profile {}, QoS: {})", o.domain,
                 participant.profile(), runtime::describe_qos_settings(qos));
    const auto wait_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(o.wait_s));
    while (!stop.requested() && Clock::now() < wait_end &&
           (writer.matched() == 0 || reader.matched() == 0)) {
      stop.wait_until(Clock::now() + std::chrono::milliseconds(20));
    }
    if (writer.matched() == 0 || reader.matched() == 0) {
      spdlog::error(
          "coopctl latency --ping: no pong matched on domain {} within {:.1f} s{} (run `coopctl "
          "latency --pong` there, with the same --qos and profile)",
          o.domain, o.wait_s,
          writer.incompatible() > 0 ? ": a pong was found with another QoS (QoS MISMATCH above)"
                                    : "");
      return 1;
    }
    // Warm-up (not measured): until echoes come back.
    int warm = 0;
    while (!stop.requested() && Clock::now() < wait_end && (rtts.echoes() == 0 || warm < 10)) {
      send(false);
      ++warm;
      stop.wait_until(Clock::now() + std::chrono::milliseconds(10));
    }
    if (rtts.echoes() == 0) {
      spdlog::error("coopctl latency --ping: the pong matched but echoed none of {} pings", warm);
      return 1;
    }
    stop.wait_until(Clock::now() + std::chrono::milliseconds(50));
    rtts.arm(writer.seq() + 1, o.count);
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
    const auto t0 = Clock::now() + std::chrono::milliseconds(1);
    unsigned sent = 0;
    for (; sent < o.count && !stop.requested(); ++sent) {
      std::this_thread::sleep_until(t0 + period * static_cast<long>(sent));
      send(true);
    }
    const double send_s = std::chrono::duration<double>(Clock::now() - t0).count();
    // Echoes still in flight: at least 0.5 s, or three of the slowest round trips so far (5 s
    // at most).
    const auto drain =
        std::clamp<Clock::duration>(std::chrono::nanoseconds(3 * rtts.max_rtt_ns()),
                                    std::chrono::milliseconds(500), std::chrono::seconds(5));
    const auto drain_end = Clock::now() + drain;
    while (Clock::now() < drain_end && rtts.received() < sent && !stop.requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const std::vector<double> rtt_us = rtts.rtt_us();
    const latency::Distribution rtt = latency::summarize(rtt_us);
    const latency::Distribution one_way = bench::halve(rtt);
    const std::uint64_t received = rtt.count;
    const std::uint64_t lost = sent - received;
    std::printf(
        "ping: %u pings at %g Hz (%.1f s) to '%s', payload %u B, domain %d, profile %s, QoS: %s\n"
        "  %-6s %8s %6s | %9s %9s %9s %9s\n",
        sent, o.rate_hz, send_s, rtts.pong().c_str(), bytes, o.domain,
        participant.profile().c_str(), runtime::describe_qos_settings(qos).c_str(), "", "count",
        "lost", "p50 us", "p90 us", "p99 us", "max us");
    std::fputs(row("RTT", received, lost, rtt).c_str(), stdout);
    std::fputs(row("RTT/2", received, lost, one_way).c_str(), stdout);
    std::printf("  lost %llu of %u (%.2f %%); RTT on this process's steady clock only\n",
                static_cast<unsigned long long>(lost), sent,
                sent > 0 ? 100.0 * static_cast<double>(lost) / sent : 0.0);
    std::fflush(stdout);
    if (!o.json_path.empty()) {
      std::ofstream f(o.json_path);
      f << "{\"mode\": \"ping\", \"domain\": " << o.domain
        << ", \"profile\": " << latency::json_string(participant.profile())
        << ", \"qos\": " << latency::json_string(runtime::format_qos_settings(qos))
        << ", \"pong\": " << latency::json_string(rtts.pong())
        << ", \"rate_hz\": " << latency::json_number(o.rate_hz) << ", \"payload_bytes\": " << bytes
        << ", \"sent\": " << sent << ", \"received\": " << received << ", \"lost\": " << lost
        << ", \"loss_ratio\": "
        << latency::json_number(sent > 0 ? static_cast<double>(lost) / sent : 0.0)
        << ",\n \"rtt_us\": " << latency::json_distribution(rtt)
        << ",\n \"one_way_us\": " << latency::json_distribution(one_way) << "}\n";
      f.close();
      if (!f) {
        spdlog::error("coopctl latency --ping: cannot write '{}'", o.json_path);
        return 1;
      }
      std::printf("figures written to %s\n", o.json_path.c_str());
    }
    if (received == 0) {
      spdlog::error("coopctl latency --ping: none of {} pings came back", sent);
      return 1;
    }
  } catch (const std::exception& e) {
    spdlog::error("coopctl latency --ping: {}", e.what());
    return 1;
  }
  return 0;
}

int pong_command(const PingOptions& o) {
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  dds::route_fastdds_log_to_spdlog();
  std::mutex mutex;
  std::uint64_t echoed = 0;
  std::set<std::string> pings;
  try {
    dds::Participant participant = make_participant(o, kPongName);
    if (!o.qos.empty()) participant.set_qos_settings(runtime::parse_qos_settings(o.qos));
    LaserScan echo;
    dds::Writer<LaserScan> writer(participant, ping_topic(kPongTopic, 0.0));
    dds::Reader<LaserScan> reader(participant, ping_topic(kPingTopic, 0.0),
                                  [&](const LaserScan& s, const fdds::SampleInfo&) {
                                    std::lock_guard<std::mutex> lock(mutex);
                                    echo = s;  // the Writer keeps the ping's origin stamp
                                    writer.write(echo);
                                    ++echoed;
                                    pings.insert(s.header().sender().to_string());
                                  });
    spdlog::info("pong on domain {} (profile {}, QoS: {}): echoing {}; Ctrl-C stops", o.domain,
                 participant.profile(), runtime::describe_qos_settings(participant.qos_settings()),
                 kPingTopic);
    if (o.duration_s > 0.0) {
      stop.wait_until(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(o.duration_s)));
    } else {
      stop.wait();
    }
  } catch (const std::exception& e) {
    spdlog::error("coopctl latency --pong: {}", e.what());
    return 1;
  }
  std::printf("pong: echoed %llu ping(s) from %zu sender(s)\n",
              static_cast<unsigned long long>(echoed), pings.size());
  return 0;
}

}  // namespace coop::coopctl
