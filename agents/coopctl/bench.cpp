#include "bench.hpp"

#include <net/if.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include "bench_stats.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/shm_unicast.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "host_placement.hpp"
#include "sensorsPubSubTypes.h"
#include "supervisor.hpp"

namespace coop::coopctl {

namespace fdds = eprosima::fastdds::dds;
using bench::Arrivals;
using bench::kChainHops;
using bench::Result;
using Clock = std::chrono::steady_clock;

bool network_is_loopback_only(std::string* others) {
  std::string found;
  struct if_nameindex* ifs = if_nameindex();
  if (ifs == nullptr) {
    if (others != nullptr) *others = std::string("if_nameindex: ") + std::strerror(errno);
    return false;
  }
  for (struct if_nameindex* i = ifs; i->if_index != 0 && i->if_name != nullptr; ++i) {
    if (std::strcmp(i->if_name, "lo") != 0) {
      found += (found.empty() ? "" : ", ") + std::string(i->if_name);
    }
  }
  if_freenameindex(ifs);
  if (others != nullptr) *others = found;
  return found.empty();
}

std::string enter_loopback_namespace() {
  if (geteuid() != 0) {
    return "not root: cannot create a network namespace";
  }
  // A namespace belongs to the thread that unshares: with other threads alive, they would stay
  // outside it (and so would what they create).
  std::error_code ec;
  const auto tasks = std::distance(std::filesystem::directory_iterator("/proc/self/task", ec),
                                   std::filesystem::directory_iterator());
  if (ec || tasks != 1) {
    return "the process already runs " + std::to_string(tasks) + " threads";
  }
  if (unshare(CLONE_NEWNET) != 0) {
    return std::string("unshare(CLONE_NEWNET): ") + std::strerror(errno);
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return std::string("socket: ") + std::strerror(errno);
  }
  struct ifreq ifr {};
  std::strncpy(ifr.ifr_name, "lo", IFNAMSIZ - 1);
  std::string error;
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) != 0) {
    error = std::string("SIOCGIFFLAGS lo: ") + std::strerror(errno);
  } else {
    ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    if (ioctl(fd, SIOCSIFFLAGS, &ifr) != 0) {
      error = std::string("SIOCSIFFLAGS lo up: ") + std::strerror(errno);
    }
  }
  close(fd);
  return error;
}

std::string isolate_network(std::string* where) {
  std::string others;
  if (network_is_loopback_only(&others)) {
    *where = "the caller's network namespace (lo only)";
    return "";
  }
  const std::string why = enter_loopback_namespace();
  if (!why.empty()) {
    return "this network namespace has interfaces other than lo (" + others +
           ") and a fresh one cannot be made (" + why + "); run as root, or inside 'unshare -n'";
  }
  if (!network_is_loopback_only(&others)) {
    return "interfaces other than lo (" + others + ") after unshare";
  }
  *where = "a fresh network namespace (lo only)";
  return "";
}

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

// ------------------------------------------------------------------------------ the payload

constexpr const char* kPingName = "bench_ping";  // same length as kPongName: same sizes
constexpr const char* kPongName = "bench_pong";
/// Participant name of relay k (1..kChainHops - 1), as long as kPingName.
std::string relay_name(int k) { return "bench_rly" + std::to_string(k); }

/// A LaserScan (keyed, like ddsperf's KS topic) with `rays` ranges; header strings set as our
/// Writer sets them so that the bare probe's samples have the same size.
LaserScan make_sample(std::size_t rays) {
  LaserScan s;
  s.header().sim_time_s(1.0);
  s.header().wall_time_ns(1);
  s.header().seq(1);
  s.header().sender(kPingName);
  s.header().origin().wall_time_ns(1);
  s.header().origin().seq(1);
  s.header().origin().sender(kPingName);
  s.robot_id(1);
  s.angle_min_rad(-3.14159f);
  s.angle_increment_rad(0.0174533f);
  s.range_min_m(0.05f);
  s.range_max_m(4.0f);
  s.ranges_m().assign(rays, 1.5f);
  return s;
}

std::uint32_t serialized_size(const LaserScan& s) {
  LaserScanPubSubType type;
  return type.getSerializedSizeProvider(const_cast<LaserScan*>(&s))();
}

/// The fewest rays whose serialized sample (encapsulation included) is at least `bytes`.
std::size_t rays_for(std::size_t bytes) {
  std::size_t rays = 0;
  while (rays < kMaxLaserRays && serialized_size(make_sample(rays)) < bytes) {
    ++rays;
  }
  return rays;
}

struct QosVariant {
  const char* name;     ///< best_effort | reliable
  const char* profile;  ///< endpoint profile of coop_profiles.xml
};
// The endpoint profiles of our periodic topics: realtime (stream) and lockstep (stream_lockstep).
constexpr QosVariant kQos[] = {{"best_effort", "stream"}, {"reliable", "stream_lockstep"}};

std::string topic_name(const std::string& impl, const std::string& dir, const QosVariant& q) {
  return "coop_bench/" + impl + "/" + dir + "_" + q.name;
}

/// Hop k (1..kChainHops) of the chain: the source writes hop 1, relay k reads hop k and writes
/// hop k + 1, the sink reads hop kChainHops.
std::string chain_topic(const std::string& impl, int hop, const QosVariant& q) {
  return topic_name(impl, "chain" + std::to_string(hop), q);
}

/// The topics an end writes (`out`) and reads (`in`). The ping end of one hop writes pings and
/// reads echoes; that of the chain writes hop 1 (the source) and reads the last hop (the sink).
struct Ends {
  std::string out;
  std::string in;
  bool chain = false;
};

Ends ping_ends(const std::string& impl, const QosVariant& q, int hops) {
  if (hops == 1) return {topic_name(impl, "ping", q), topic_name(impl, "pong", q), false};
  return {chain_topic(impl, 1, q), chain_topic(impl, hops, q), true};
}

/// The far end in a child process: `hop` 0 is the pong (reads pings, writes echoes), 1 ..
/// kChainHops - 1 the relay from hop `hop` to hop `hop` + 1.
Ends far_ends(const std::string& impl, const QosVariant& q, int hop) {
  if (hop == 0) return {topic_name(impl, "pong", q), topic_name(impl, "ping", q), false};
  return {chain_topic(impl, hop + 1, q), chain_topic(impl, hop, q), true};
}

/// Stamps a sample at its source: header.sim_time_s = this process's steady clock. Neither the
/// relays nor coop's Writer change that field.
void stamp(LaserScan& s) { s.header().sim_time_s(bench::stamp_to_s(steady_ns())); }

/// A sample back at the ping end (`seq`: its number at the source): the round trip of an echo,
/// or at the chain's end the one-way latency from the source's stamp.
void on_return(Arrivals& sink, bool chain, std::uint64_t seq, const LaserScan& s) {
  const std::int64_t now = steady_ns();
  if (chain) {
    sink.arrived(seq, now - bench::stamp_from_s(s.header().sim_time_s()));
  } else {
    sink.echo(seq, now);
  }
}

// --------------------------------------------------------------- round trips, either probe

/// The ping end of one probe (or the chain's source and sink): publishes pings, hands what
/// comes back to the sink.
class PingSide {
 public:
  virtual ~PingSide() = default;
  /// Both directions matched.
  virtual bool matched() const = 0;
  /// Sequence number the next ping will carry.
  virtual std::uint64_t next_seq() const = 0;
  virtual void send() = 0;
};

/// Paced pings: wait for the match, warm up until samples come back, then `n` pings at
/// `rate_hz`. One hop: the RTT of each echo from the steady clock of this process, one way =
/// RTT / 2; the chain (`hops` > 1): sink time - source stamp, the same clock.
Result measure(PingSide& ping, Arrivals& sink, const std::string& impl, const QosVariant& q,
               double rate_hz, std::size_t n, int hops) {
  Result r;
  r.impl = impl;
  r.qos = q.name;
  r.rate_hz = rate_hz;
  r.hops = hops;
  const auto match_deadline = Clock::now() + std::chrono::seconds(10);
  while (!ping.matched() && Clock::now() < match_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!ping.matched()) {
    r.note = hops == 1 ? "ping and pong did not match within 10 s"
                       : "source and sink did not match the relays within 10 s";
    return r;
  }
  sink.arm(0, 0);
  const std::uint64_t before = sink.returns();
  // The chain's middle relays may still be discovering each other.
  const auto warm_deadline = Clock::now() + std::chrono::seconds(hops == 1 ? 5 : 10);
  int warm_sent = 0;
  while (Clock::now() < warm_deadline && (sink.returns() == before || warm_sent < 20)) {
    ping.send();
    ++warm_sent;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (sink.returns() == before) {
    r.note = hops == 1 ? "no echo within 5 s" : "nothing through the chain within 10 s";
    return r;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  sink.arm(ping.next_seq(), n);
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
  const auto start = Clock::now() + std::chrono::milliseconds(1);
  for (std::size_t i = 0; i < n; ++i) {
    std::this_thread::sleep_until(start + period * static_cast<long>(i));
    sink.sent(ping.next_seq(), steady_ns());
    ping.send();
  }
  r.sent = n;
  const auto drain_deadline = Clock::now() + std::chrono::milliseconds(300);
  while (Clock::now() < drain_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::vector<double> figures_us = sink.figures_us();
  r.received = figures_us.size();
  if (hops == 1) {
    r.rtt_us = latency::summarize(std::move(figures_us));
    r.one_way_us = bench::halve(r.rtt_us);
  } else {
    r.one_way_us = latency::summarize(std::move(figures_us));
  }
  r.ok = r.received > 0;
  if (!r.ok) r.note = hops == 1 ? "no echo during the measurement" : "nothing reached the sink";
  return r;
}

// --------------------------------------------------------------------- the bare Fast DDS probe

/// A plain DomainParticipant from coop's XML participant profile (loaded from the same file,
/// get_participant_qos_from_profile), with the LaserScan type registered.
class BareParticipant {
 public:
  BareParticipant(int domain, const std::string& profile, const char* name) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    const std::string file = dds::default_profiles_file();
    if (factory->load_XML_profiles_file(file) != dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError("profiles file '" + file + "' could not be loaded");
    }
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(profile, qos) != dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError("participant profile '" + profile + "' not found in '" + file + "'");
    }
    dds::apply_unicast_property(qos, profile);  // the same locators as a coop participant
    qos.name(name);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
    if (participant_ == nullptr) {
      throw dds::DdsError("cannot create the bare participant on domain " + std::to_string(domain));
    }
    type_ = fdds::TypeSupport(new LaserScanPubSubType());
    type_.register_type(participant_);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      throw dds::DdsError("cannot create the bare publisher/subscriber");
    }
  }
  ~BareParticipant() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  BareParticipant(const BareParticipant&) = delete;
  BareParticipant& operator=(const BareParticipant&) = delete;

  fdds::DataWriter* writer(const std::string& topic, const char* profile) {
    fdds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) !=
        dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError(std::string("writer profile '") + profile + "' not found");
    }
    qos.data_sharing().off();  // as coop's endpoints (endpoints.cpp)
    fdds::DataWriter* w = publisher_->create_datawriter(this->topic(topic), qos);
    if (w == nullptr) throw dds::DdsError("cannot create the bare writer on " + topic);
    return w;
  }
  fdds::DataReader* reader(const std::string& topic, const char* profile,
                           fdds::DataReaderListener* listener) {
    fdds::DataReaderQos qos;
    if (subscriber_->get_datareader_qos_from_profile(profile, qos) !=
        dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError(std::string("reader profile '") + profile + "' not found");
    }
    qos.data_sharing().off();
    fdds::DataReader* r = subscriber_->create_datareader(this->topic(topic), qos, listener);
    if (r == nullptr) throw dds::DdsError("cannot create the bare reader on " + topic);
    return r;
  }
  void destroy(fdds::DataWriter* w) { publisher_->delete_datawriter(w); }
  void destroy(fdds::DataReader* r) { subscriber_->delete_datareader(r); }

 private:
  fdds::Topic* topic(const std::string& name) {
    if (fdds::TopicDescription* d = participant_->lookup_topicdescription(name)) {
      return static_cast<fdds::Topic*>(d);
    }
    fdds::Topic* t =
        participant_->create_topic(name, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw dds::DdsError("cannot create topic " + name);
    return t;
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::TypeSupport type_;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

/// Takes every sample and hands it to `fn` (on the Fast DDS listener thread).
class TakeListener : public fdds::DataReaderListener {
 public:
  explicit TakeListener(std::function<void(LaserScan&)> fn) : fn_(std::move(fn)) {}
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == dds::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) fn_(sample_);
    }
  }

 private:
  std::function<void(LaserScan&)> fn_;
  LaserScan sample_;
};

bool writer_matched(fdds::DataWriter* w) {
  fdds::PublicationMatchedStatus s;
  return w->get_publication_matched_status(s) == dds::ReturnCode_t::RETCODE_OK &&
         s.current_count > 0;
}
bool reader_matched(fdds::DataReader* r) {
  fdds::SubscriptionMatchedStatus s;
  return r->get_subscription_matched_status(s) == dds::ReturnCode_t::RETCODE_OK &&
         s.current_count > 0;
}

class BarePing : public PingSide {
 public:
  BarePing(BareParticipant& p, const QosVariant& q, Arrivals& sink, LaserScan sample,
           const Ends& ends)
      : participant_(p),
        sample_(std::move(sample)),
        listener_([&sink, chain = ends.chain](LaserScan& s) {
          on_return(sink, chain, s.header().seq(), s);
        }) {
    writer_ = p.writer(ends.out, q.profile);
    reader_ = p.reader(ends.in, q.profile, &listener_);
  }
  ~BarePing() override {
    reader_->set_listener(nullptr);
    participant_.destroy(reader_);
    participant_.destroy(writer_);
  }
  bool matched() const override { return writer_matched(writer_) && reader_matched(reader_); }
  std::uint64_t next_seq() const override { return seq_ + 1; }
  void send() override {
    sample_.header().seq(++seq_);
    stamp(sample_);
    writer_->write(&sample_);
  }

 private:
  BareParticipant& participant_;
  LaserScan sample_;
  TakeListener listener_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  std::uint64_t seq_ = 0;
};

/// The pong end of the bare probe, or a relay of its chain: every sample read on `ends.in`
/// written unchanged on `ends.out`.
class BareRelay {
 public:
  BareRelay(BareParticipant& p, const QosVariant& q, const Ends& ends)
      : participant_(p), listener_([this](LaserScan& s) { writer_->write(&s); }) {
    writer_ = p.writer(ends.out, q.profile);
    reader_ = p.reader(ends.in, q.profile, &listener_);
  }
  // set_listener(nullptr) does not wait for a callback already running: the reader is deleted
  // (after which none runs) before the listener and the writer it writes through go.
  ~BareRelay() {
    reader_->set_listener(nullptr);
    participant_.destroy(reader_);
    participant_.destroy(writer_);
  }

 private:
  BareParticipant& participant_;
  TakeListener listener_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// ------------------------------------------------------------------ coop's Writer / Reader

using BenchTopic = dds::TopicDef<LaserScan, LaserScanPubSubType>;

/// A topic outside the table, with the table's fields: keyed, endpoint profile `q.profile`.
BenchTopic coop_topic(const std::string& name_storage, const QosVariant& q) {
  return BenchTopic{{name_storage, "coop::LaserScan", "sensors.idl", q.profile, 0.0, 0.0, true}};
}

class CoopPing : public PingSide {
 public:
  CoopPing(dds::Participant& p, const QosVariant& q, Arrivals& sink, LaserScan sample,
           const Ends& ends)
      : out_name_(ends.out),
        in_name_(ends.in),
        sample_(std::move(sample)),
        writer_(p, coop_topic(out_name_, q)),
        reader_(p, coop_topic(in_name_, q),
                [&sink, chain = ends.chain](const LaserScan& s, const fdds::SampleInfo&) {
                  // The pong's and the relays' writers keep the origin: the ping's own stamp.
                  on_return(sink, chain, s.header().origin().seq(), s);
                }) {}
  bool matched() const override { return writer_.matched() > 0 && reader_.matched() > 0; }
  std::uint64_t next_seq() const override { return writer_.seq() + 1; }
  void send() override {
    sample_.header().origin(Origin{});  // a fresh sample: the writer stamps it as its own origin
    stamp(sample_);
    writer_.write(sample_);
  }

 private:
  std::string out_name_;  // the topics' names (TopicInfo holds views of them)
  std::string in_name_;
  LaserScan sample_;
  dds::Writer<LaserScan> writer_;
  dds::Reader<LaserScan> reader_;
};

/// The pong end through coop, or a relay of its chain: each sample read on `ends.in` is copied
/// and published on `ends.out` by a coop::dds::Writer (which stamps its own header and keeps
/// the sample's origin and sim_time_s).
class CoopRelay {
 public:
  CoopRelay(dds::Participant& p, const QosVariant& q, const Ends& ends)
      : in_name_(ends.in),
        out_name_(ends.out),
        writer_(p, coop_topic(out_name_, q)),
        reader_(p, coop_topic(in_name_, q), [this](const LaserScan& s, const fdds::SampleInfo&) {
          echo_ = s;
          writer_.write(echo_);
        }) {}

 private:
  std::string in_name_;
  std::string out_name_;
  LaserScan echo_;
  dds::Writer<LaserScan> writer_;
  dds::Reader<LaserScan> reader_;
};

// ---------------------------------------------------------------------------- child processes

/// Starts argv with stdout and stderr into `out_path` and `env` added to the environment; the
/// child gets SIGTERM when this process dies.
pid_t spawn(const std::vector<std::string>& argv, const std::string& out_path,
            const std::vector<std::string>& env = {}) {
  SpawnOptions o;
  o.env = env;
  return spawn_child(argv, out_path, o);
}

/// Waits for the child up to `timeout`; returns its exit status or -1 if still running.
int wait_child(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    if (r < 0 || Clock::now() >= deadline) {
      return r < 0 ? 0 : -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void stop_child(pid_t pid) {
  kill(pid, SIGTERM);
  if (wait_child(pid, std::chrono::milliseconds(3000)) < 0) {
    kill(pid, SIGKILL);
    wait_child(pid, std::chrono::milliseconds(1000));
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string temp_path(const std::string& stem) {
  return "/tmp/coop-bench-" + std::to_string(getpid()) + "-" + stem + ".txt";
}

// ------------------------------------------------------------------------------- the phases

struct BenchConfig {
  int domain = 0;
  std::string profile;
  std::vector<double> rates;
  std::size_t samples = 0;  ///< 0: 3 s at 100 Hz, 2 s at 1 kHz
  std::size_t rays = 0;
  std::uint32_t payload = 0;
};

std::size_t samples_at(const BenchConfig& c, double rate) {
  if (c.samples > 0) return c.samples;
  return rate <= 200.0 ? static_cast<std::size_t>(3.0 * rate)
                       : static_cast<std::size_t>(2.0 * rate);
}

std::string rate_text(double rate) { return std::to_string(static_cast<long>(rate)) + "Hz"; }

/// ddsperf ping + pong (its own two processes), Cyclone pinned to 127.0.0.1.
std::vector<Result> run_ddsperf(const BenchConfig& c, const std::string& exe) {
  std::vector<Result> out;
  const std::vector<std::string> env = {
      "CYCLONEDDS_URI=<CycloneDDS><Domain><General><Interfaces><NetworkInterface "
      "address=\"127.0.0.1\"/></Interfaces></General></Domain></CycloneDDS>"};
  for (const QosVariant& q : kQos) {
    for (double rate : c.rates) {
      Result r;
      r.impl = "ddsperf";
      r.qos = q.name;
      r.rate_hz = rate;
      const std::size_t n = samples_at(c, rate);
      const long seconds = std::max(1L, std::lround(std::ceil(static_cast<double>(n) / rate)));
      std::vector<std::string> common = {exe, "-i", std::to_string(c.domain)};
      if (std::string(q.name) == "best_effort") common.push_back("-u");
      std::vector<std::string> pong = common;
      pong.insert(pong.end(), {"-D", std::to_string(seconds + 5), "pong"});
      std::vector<std::string> ping = common;
      // One more second than measured: the first line (discovery, start) is left out.
      ping.insert(ping.end(), {"-D", std::to_string(seconds + 1), "ping", rate_text(rate), "size",
                               std::to_string(c.payload)});
      const std::string pong_out = temp_path("ddsperf-pong");
      const std::string ping_out = temp_path("ddsperf-ping");
      const pid_t pong_pid = spawn(pong, pong_out, env);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      const pid_t ping_pid = spawn(ping, ping_out, env);
      const int rc = wait_child(ping_pid, std::chrono::seconds(seconds + 15));
      if (rc < 0) stop_child(ping_pid);
      stop_child(pong_pid);
      const std::string text = read_file(ping_out);
      std::remove(ping_out.c_str());
      std::remove(pong_out.c_str());
      const auto lines = bench::parse_ddsperf_output(text);
      r.rtt_us = bench::aggregate_ddsperf(lines, 1);
      r.one_way_us = bench::halve(r.rtt_us);
      r.received = r.rtt_us.count;
      r.sent = r.rtt_us.count;
      r.ok = r.rtt_us.count > 0;
      if (!r.ok) {
        r.note = "no round trip reported (exit " + std::to_string(rc) + ")";
        spdlog::warn("ddsperf {} {}: no round trip reported; its output:\n{}", q.name,
                     rate_text(rate), text);
      }
      out.push_back(r);
    }
  }
  return out;
}

/// Rows for every QoS and rate of `impl` over `hops` that were not measured, saying why.
std::vector<Result> unmeasured(const std::string& impl, int hops, const std::vector<double>& rates,
                               const std::string& why) {
  std::vector<Result> out;
  for (const QosVariant& q : kQos) {
    for (double rate : rates) {
      Result r;
      r.impl = impl;
      r.qos = q.name;
      r.rate_hz = rate;
      r.hops = hops;
      r.note = why;
      out.push_back(r);
    }
  }
  return out;
}

/// One probe implementation over one hop (`hops` 1: the pong in a child process) or the chain
/// (`hops` - 1 relay processes); the pings (the chain's source and sink) here.
std::vector<Result> run_probe(const BenchConfig& c, const std::string& impl, int hops) {
  std::vector<Result> out;
  std::vector<std::pair<pid_t, std::string>> far;  // the child processes and their logs
  const std::vector<std::string> common = {"--domain", std::to_string(c.domain), "--profile",
                                           c.profile};
  const std::string label = hops == 1 ? impl : impl + " chain";
  const auto fail_all = [&](const std::string& why) {
    const auto rows = unmeasured(impl, hops, c.rates, why);
    out.insert(out.end(), rows.begin(), rows.end());
  };
  try {
    std::vector<int> far_hops;  // 0: the pong; 1 .. hops - 1: the chain's relays
    if (hops == 1) far_hops.push_back(0);
    for (int hop = 1; hop < hops; ++hop) far_hops.push_back(hop);
    for (int hop : far_hops) {
      const std::string log =
          temp_path((hop == 0 ? "pong-" : "relay" + std::to_string(hop) + "-") + impl);
      std::vector<std::string> argv = {self_executable(),  "bench", "--far-end", impl, "--hop",
                                       std::to_string(hop)};
      argv.insert(argv.end(), common.begin(), common.end());
      far.emplace_back(spawn(argv, log), log);
    }
    Arrivals sink;
    const LaserScan sample = make_sample(c.rays);
    if (impl == "fastdds_bare") {
      BareParticipant p(c.domain, c.profile, kPingName);
      for (const QosVariant& q : kQos) {
        BarePing ping(p, q, sink, sample, ping_ends(impl, q, hops));
        for (double rate : c.rates) {
          out.push_back(measure(ping, sink, impl, q, rate, samples_at(c, rate), hops));
        }
      }
    } else {
      dds::Participant p(dds::ParticipantOptions{c.domain, c.profile, "", kPingName});
      for (const QosVariant& q : kQos) {
        CoopPing ping(p, q, sink, sample, ping_ends(impl, q, hops));
        for (double rate : c.rates) {
          out.push_back(measure(ping, sink, impl, q, rate, samples_at(c, rate), hops));
        }
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("bench {}: {}", label, e.what());
    out.clear();
    fail_all(e.what());
  }
  for (const auto& [pid, log] : far) stop_child(pid);
  for (const Result& r : out) {
    if (!r.ok) {
      std::string logs;
      for (const auto& [pid, log] : far) logs += "--- " + log + ":\n" + read_file(log);
      spdlog::warn("bench {} {} {} Hz not measured ({}); far-end logs:\n{}", label, r.qos,
                   r.rate_hz, r.note, logs);
      break;
    }
  }
  for (const auto& [pid, log] : far) std::remove(log.c_str());
  return out;
}

/// `coopctl bench --far-end IMPL --hop K`: the pong (K = 0) or relay K of the chain, both QoS,
/// until SIGTERM or the parent's death.
int run_far_end(const std::string& impl, int hop, int domain, const std::string& profile) {
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  runtime::exit_with_parent();
  const std::string role = hop == 0 ? "pong" : "relay " + std::to_string(hop);
  std::string others;
  if (!network_is_loopback_only(&others)) {
    spdlog::error("bench {}: refusing to run: interfaces other than lo here ({})", role, others);
    return 1;
  }
  if (hop < 0 || hop >= kChainHops) {
    spdlog::error("bench {}: --hop must be 0 (pong) .. {} (relays)", role, kChainHops - 1);
    return 2;
  }
  dds::route_fastdds_log_to_spdlog();
  const std::string name = hop == 0 ? std::string(kPongName) : relay_name(hop);
  try {
    if (impl == "fastdds_bare") {
      BareParticipant p(domain, profile, name.c_str());
      BareRelay be(p, kQos[0], far_ends(impl, kQos[0], hop));
      BareRelay rel(p, kQos[1], far_ends(impl, kQos[1], hop));
      stop.wait();
    } else if (impl == "coop") {
      dds::Participant p(dds::ParticipantOptions{domain, profile, "", name});
      CoopRelay be(p, kQos[0], far_ends(impl, kQos[0], hop));
      CoopRelay rel(p, kQos[1], far_ends(impl, kQos[1], hop));
      stop.wait();
    } else {
      spdlog::error("bench {}: unknown implementation '{}'", role, impl);
      return 2;
    }
  } catch (const std::exception& e) {
    spdlog::error("bench {} {}: {}", role, impl, e.what());
    return 1;
  }
  return 0;
}

std::string load_average() {
  std::string s = read_file("/proc/loadavg");
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string machine_text() {
  struct utsname u {};
  uname(&u);
  std::string cpu;
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  return std::to_string(std::thread::hardware_concurrency()) + " cores" +
         (cpu.empty() ? "" : " (" + cpu + ")") + ", Linux " + u.release;
}

}  // namespace

int bench_command(int argc, char** argv) {
  runtime::setup_logging("coopctl", spdlog::level::info);
  std::string json_path;
  double rate = 0.0;
  unsigned samples = 0;
  unsigned payload = 256;
  int domain = -1;
  std::string profile;
  std::string far_end;
  int hop = 0;
  bool skip_ddsperf = false;
  bool skip_chain = false;
  runtime::OptionParser parser("coopctl bench",
                               "Latency baseline in a loopback-only network namespace: one hop "
                               "(RTT/2) of ddsperf, bare Fast DDS and coop, and a 4-hop chain "
                               "(one way) of bare Fast DDS and coop.");
  parser.add("json", "also write the figures to this JSON file", &json_path);
  parser.add("rate", "ping rate, Hz (0: 100 and 1000)", &rate);
  parser.add("samples", "pings per measurement (0: 3 s at 100 Hz, 2 s at 1 kHz)", &samples);
  parser.add("payload", "serialized sample size, bytes", &payload);
  parser.add("domain", "DDS domain (-1: 200 + pid % 33)", &domain);
  parser.add("profile", "participant profile (default: coop's)", &profile);
  parser.add_flag("no-ddsperf", "leave out Cyclone DDS's ddsperf", &skip_ddsperf);
  parser.add_flag("no-chain", "leave out the 4-hop chain (about 30 s)", &skip_chain);
  parser.add("far-end", "internal: run a far end of IMPL (fastdds_bare | coop), see --hop",
             &far_end);
  parser.add("hop", "internal, with --far-end: 0 the pong, K = 1..3 the chain's relay K -> K+1",
             &hop);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl bench")) {
    return *rc;
  }
  if (!parser.positional().empty()) {
    std::fprintf(stderr, "coopctl bench: unexpected argument '%s'\n",
                 parser.positional()[0].c_str());
    return 2;
  }
  if (profile.empty()) profile = dds::default_profile();
  // 200..232: away from the teams' default 0 and the tests' 100..199 (namespaces share /dev/shm,
  // where Fast DDS's shared-memory discovery would still meet them).
  if (domain < 0) domain = 200 + static_cast<int>(getpid() % 33);
  if (domain > 232) {
    std::fprintf(stderr, "coopctl bench: error: --domain must be 0..232\n");
    return 2;
  }
  if (!far_end.empty()) {
    return run_far_end(far_end, hop, domain, profile);
  }
  if (rate < 0.0 || (rate > 0.0 && (rate < 1.0 || rate > 20000.0))) {
    std::fprintf(stderr, "coopctl bench: error: --rate must be within 1..20000 Hz\n");
    return 2;
  }

  // The network rule: every byte stays in a namespace that has nothing but lo.
  std::string network;
  if (const std::string why = isolate_network(&network); !why.empty()) {
    spdlog::error("coopctl bench: refusing to run: {}", why);
    return 1;
  }
  dds::route_fastdds_log_to_spdlog();

  const auto t0 = Clock::now();
  BenchConfig c;
  c.domain = domain;
  c.profile = profile;
  c.rates = rate > 0.0 ? std::vector<double>{rate} : std::vector<double>{100.0, 1000.0};
  c.samples = samples;
  c.rays = rays_for(payload);
  c.payload = serialized_size(make_sample(c.rays));
  bench::Conditions cond;
  cond.machine = machine_text();
  cond.load_before = load_average();
  cond.network = network;
  cond.payload_bytes = c.payload;
  cond.domain = domain;
  cond.profile = profile;
  spdlog::info("bench: payload {} B (LaserScan, {} rays), domain {}, profile {}, in {}", c.payload,
               c.rays, domain, profile, network);

  std::vector<Result> results;
  const std::string ddsperf = skip_ddsperf ? std::string() : find_in_path("ddsperf");
  if (ddsperf.empty()) {
    for (const QosVariant& q : kQos) {
      for (double r : c.rates) {
        Result x;
        x.impl = "ddsperf";
        x.qos = q.name;
        x.rate_hz = r;
        x.note = skip_ddsperf ? "--no-ddsperf" : "ddsperf not found (cyclonedds-tools)";
        results.push_back(x);
      }
    }
  } else {
    spdlog::info("bench: Cyclone DDS ddsperf ({})", ddsperf);
    const auto r = run_ddsperf(c, ddsperf);
    results.insert(results.end(), r.begin(), r.end());
  }
  for (const char* impl : {"fastdds_bare", "coop"}) {
    spdlog::info("bench: {}", impl);
    const auto r = run_probe(c, impl, 1);
    results.insert(results.end(), r.begin(), r.end());
  }
  for (const char* impl : {"fastdds_bare", "coop"}) {
    if (skip_chain) {
      const auto rows = unmeasured(impl, kChainHops, c.rates, "--no-chain");
      results.insert(results.end(), rows.begin(), rows.end());
      continue;
    }
    spdlog::info("bench: {} chain, {} hops", impl, kChainHops);
    const auto r = run_probe(c, impl, kChainHops);
    results.insert(results.end(), r.begin(), r.end());
  }
  // Rows grouped by hops (one hop, then the chain), rate, QoS, then implementation.
  std::vector<Result> ordered;
  for (int hops : {1, kChainHops}) {
    for (double r : c.rates) {
      for (const QosVariant& q : kQos) {
        for (const char* impl : {"ddsperf", "fastdds_bare", "coop"}) {
          for (const Result& x : results) {
            if (x.hops == hops && x.rate_hz == r && x.qos == q.name && x.impl == impl) {
              ordered.push_back(x);
            }
          }
        }
      }
    }
  }
  cond.load_after = load_average();
  cond.duration_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::fputs(bench::format_table(ordered, cond).c_str(), stdout);
  std::fflush(stdout);
  if (!json_path.empty()) {
    std::ofstream out(json_path);
    out << bench::to_json(ordered, cond);
    out.close();
    if (!out) {
      spdlog::error("coopctl bench: cannot write '{}'", json_path);
      return 1;
    }
    std::printf("figures written to %s\n", json_path.c_str());
  }
  bool any_probe = false;
  for (const Result& r : ordered) {
    any_probe = any_probe || (r.ok && r.impl != "ddsperf");
  }
  return any_probe ? 0 : 1;
}

}  // namespace coop::coopctl
