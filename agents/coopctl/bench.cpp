#include "bench.hpp"

#include <fcntl.h>
#include <net/if.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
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
#include "sensorsPubSubTypes.h"

extern char** environ;

namespace coop::coopctl {

namespace fdds = eprosima::fastdds::dds;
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

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

// ------------------------------------------------------------------------------ the payload

constexpr const char* kPingName = "bench_ping";  // same length as kPongName: same sizes
constexpr const char* kPongName = "bench_pong";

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

std::string topic_name(const std::string& impl, const char* dir, const QosVariant& q) {
  return "coop_bench/" + impl + "/" + dir + "_" + q.name;
}

// --------------------------------------------------------------- round trips, either probe

/// Send times of the measured pings and the round trips of their echoes.
class EchoSink {
 public:
  void arm(std::uint64_t base_seq, std::size_t n) {
    std::lock_guard<std::mutex> lock(mutex_);
    base_ = base_seq;
    sent_.assign(n, 0);
    rtt_.assign(n, -1);
  }
  void sent(std::uint64_t seq, std::int64_t t_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (seq >= base_ && seq - base_ < sent_.size()) sent_[seq - base_] = t_ns;
  }
  void echo(std::uint64_t seq, std::int64_t t_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++echoes_;
    if (seq >= base_ && seq - base_ < sent_.size()) {
      const std::size_t i = seq - base_;
      if (sent_[i] != 0 && rtt_[i] < 0) rtt_[i] = t_ns - sent_[i];
    }
  }
  std::uint64_t echoes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return echoes_;
  }
  std::vector<std::int64_t> rtts() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return rtt_;
  }

 private:
  mutable std::mutex mutex_;
  std::uint64_t base_ = 0;
  std::vector<std::int64_t> sent_;
  std::vector<std::int64_t> rtt_;
  std::uint64_t echoes_ = 0;
};

/// The ping end of one probe: publishes pings, hands echoes to the sink.
class PingSide {
 public:
  virtual ~PingSide() = default;
  /// Both directions matched.
  virtual bool matched() const = 0;
  /// Sequence number the next ping will carry.
  virtual std::uint64_t next_seq() const = 0;
  virtual void send() = 0;
};

/// Paced pings: wait for the match, warm up until echoes come back, then `n` pings at
/// `rate_hz`; the RTT of each echo from the steady clock of this process.
Result measure(PingSide& ping, EchoSink& sink, const std::string& impl, const QosVariant& q,
               double rate_hz, std::size_t n) {
  Result r;
  r.impl = impl;
  r.qos = q.name;
  r.rate_hz = rate_hz;
  const auto match_deadline = Clock::now() + std::chrono::seconds(10);
  while (!ping.matched() && Clock::now() < match_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!ping.matched()) {
    r.note = "ping and pong did not match within 10 s";
    return r;
  }
  sink.arm(0, 0);
  const std::uint64_t before = sink.echoes();
  const auto warm_deadline = Clock::now() + std::chrono::seconds(5);
  int warm_sent = 0;
  while (Clock::now() < warm_deadline && (sink.echoes() == before || warm_sent < 20)) {
    ping.send();
    ++warm_sent;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (sink.echoes() == before) {
    r.note = "no echo within 5 s";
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
  std::vector<double> rtt_us;
  for (std::int64_t v : sink.rtts()) {
    if (v >= 0) rtt_us.push_back(static_cast<double>(v) / 1e3);
  }
  r.received = rtt_us.size();
  r.rtt_us = latency::summarize(std::move(rtt_us));
  r.one_way_us = bench::halve(r.rtt_us);
  r.ok = r.received > 0;
  if (!r.ok) r.note = "no echo during the measurement";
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
  BarePing(BareParticipant& p, const QosVariant& q, EchoSink& sink, LaserScan sample)
      : participant_(p),
        sample_(std::move(sample)),
        listener_([&sink](LaserScan& s) { sink.echo(s.header().seq(), steady_ns()); }) {
    writer_ = p.writer(topic_name("fastdds_bare", "ping", q), q.profile);
    reader_ = p.reader(topic_name("fastdds_bare", "pong", q), q.profile, &listener_);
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

/// The pong end of the bare probe: every ping written back unchanged.
class BarePong {
 public:
  BarePong(BareParticipant& p, const QosVariant& q)
      : listener_([this](LaserScan& s) { writer_->write(&s); }) {
    writer_ = p.writer(topic_name("fastdds_bare", "pong", q), q.profile);
    reader_ = p.reader(topic_name("fastdds_bare", "ping", q), q.profile, &listener_);
  }
  ~BarePong() { reader_->set_listener(nullptr); }

 private:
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
  CoopPing(dds::Participant& p, const QosVariant& q, EchoSink& sink, LaserScan sample)
      : ping_name_(topic_name("coop", "ping", q)),
        pong_name_(topic_name("coop", "pong", q)),
        sample_(std::move(sample)),
        writer_(p, coop_topic(ping_name_, q)),
        reader_(p, coop_topic(pong_name_, q), [&sink](const LaserScan& s, const fdds::SampleInfo&) {
          // The pong's writer keeps the origin: the ping's own stamp.
          sink.echo(s.header().origin().seq(), steady_ns());
        }) {}
  bool matched() const override { return writer_.matched() > 0 && reader_.matched() > 0; }
  std::uint64_t next_seq() const override { return writer_.seq() + 1; }
  void send() override {
    sample_.header().origin(Origin{});  // a fresh sample: the writer stamps it as its own origin
    writer_.write(sample_);
  }

 private:
  std::string ping_name_;  // the topics' names (TopicInfo holds views of them)
  std::string pong_name_;
  LaserScan sample_;
  dds::Writer<LaserScan> writer_;
  dds::Reader<LaserScan> reader_;
};

/// The pong end through coop: each ping is copied and published by a coop::dds::Writer (which
/// stamps its own header and keeps the ping's origin).
class CoopPong {
 public:
  CoopPong(dds::Participant& p, const QosVariant& q)
      : ping_name_(topic_name("coop", "ping", q)),
        pong_name_(topic_name("coop", "pong", q)),
        writer_(p, coop_topic(pong_name_, q)),
        reader_(p, coop_topic(ping_name_, q), [this](const LaserScan& s, const fdds::SampleInfo&) {
          echo_ = s;
          writer_.write(echo_);
        }) {}

 private:
  std::string ping_name_;
  std::string pong_name_;
  LaserScan echo_;
  dds::Writer<LaserScan> writer_;
  dds::Reader<LaserScan> reader_;
};

// ---------------------------------------------------------------------------- child processes

/// Starts argv with stdout and stderr into `out_path` and `env` added to the environment; the
/// child gets SIGTERM when this process dies.
pid_t spawn(const std::vector<std::string>& argv, const std::string& out_path,
            const std::vector<std::string>& env = {}) {
  std::vector<std::string> env_storage;
  for (char** e = environ; *e != nullptr; ++e) env_storage.emplace_back(*e);
  for (const std::string& e : env) env_storage.push_back(e);
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<std::string> args = argv;
  std::vector<char*> argp;
  for (std::string& a : args) argp.push_back(a.data());
  argp.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    const int fd = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    execve(argp[0], argp.data(), envp.data());
    _exit(127);
  }
  return pid;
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

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
  buf[n] = '\0';
  return buf;
}

std::string temp_path(const std::string& stem) {
  return "/tmp/coop-bench-" + std::to_string(getpid()) + "-" + stem + ".txt";
}

std::string find_in_path(const std::string& exe) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::string candidate = (d.empty() ? "." : d) + "/" + exe;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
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

/// One probe implementation: the pong in a child process, the pings here.
std::vector<Result> run_probe(const BenchConfig& c, const std::string& impl) {
  std::vector<Result> out;
  const std::string log = temp_path("pong-" + impl);
  const pid_t pong = spawn({self_exe(), "bench", "--pong", impl, "--domain",
                            std::to_string(c.domain), "--profile", c.profile},
                           log);
  const auto fail_all = [&](const std::string& why) {
    for (const QosVariant& q : kQos) {
      for (double rate : c.rates) {
        Result r;
        r.impl = impl;
        r.qos = q.name;
        r.rate_hz = rate;
        r.note = why;
        out.push_back(r);
      }
    }
  };
  try {
    EchoSink sink;
    const LaserScan sample = make_sample(c.rays);
    if (impl == "fastdds_bare") {
      BareParticipant p(c.domain, c.profile, kPingName);
      for (const QosVariant& q : kQos) {
        BarePing ping(p, q, sink, sample);
        for (double rate : c.rates) {
          out.push_back(measure(ping, sink, impl, q, rate, samples_at(c, rate)));
        }
      }
    } else {
      dds::Participant p(dds::ParticipantOptions{c.domain, c.profile, "", kPingName});
      for (const QosVariant& q : kQos) {
        CoopPing ping(p, q, sink, sample);
        for (double rate : c.rates) {
          out.push_back(measure(ping, sink, impl, q, rate, samples_at(c, rate)));
        }
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("bench {}: {}", impl, e.what());
    out.clear();
    fail_all(e.what());
  }
  stop_child(pong);
  for (const Result& r : out) {
    if (!r.ok) {
      spdlog::warn("bench {} {} {} Hz not measured ({}); pong log:\n{}", impl, r.qos, r.rate_hz,
                   r.note, read_file(log));
      break;
    }
  }
  std::remove(log.c_str());
  return out;
}

/// `coopctl bench --pong IMPL`: the pong process, until SIGTERM or the parent's death.
int run_pong(const std::string& impl, int domain, const std::string& profile) {
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  runtime::exit_with_parent();
  std::string others;
  if (!network_is_loopback_only(&others)) {
    spdlog::error("bench pong: refusing to run: interfaces other than lo here ({})", others);
    return 1;
  }
  dds::route_fastdds_log_to_spdlog();
  try {
    if (impl == "fastdds_bare") {
      BareParticipant p(domain, profile, kPongName);
      BarePong be(p, kQos[0]);
      BarePong rel(p, kQos[1]);
      stop.wait();
    } else if (impl == "coop") {
      dds::Participant p(dds::ParticipantOptions{domain, profile, "", kPongName});
      CoopPong be(p, kQos[0]);
      CoopPong rel(p, kQos[1]);
      stop.wait();
    } else {
      spdlog::error("bench pong: unknown implementation '{}'", impl);
      return 2;
    }
  } catch (const std::exception& e) {
    spdlog::error("bench pong {}: {}", impl, e.what());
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
  std::string pong;
  bool skip_ddsperf = false;
  runtime::OptionParser parser("coopctl bench",
                               "One-hop latency baseline: ddsperf, bare Fast DDS, coop (RTT/2), "
                               "in a loopback-only network namespace.");
  parser.add("json", "also write the figures to this JSON file", &json_path);
  parser.add("rate", "ping rate, Hz (0: 100 and 1000)", &rate);
  parser.add("samples", "pings per measurement (0: 3 s at 100 Hz, 2 s at 1 kHz)", &samples);
  parser.add("payload", "serialized sample size, bytes", &payload);
  parser.add("domain", "DDS domain (-1: 200 + pid % 33)", &domain);
  parser.add("profile", "participant profile (default: coop's)", &profile);
  parser.add_flag("no-ddsperf", "leave out Cyclone DDS's ddsperf", &skip_ddsperf);
  parser.add("pong", "internal: run the pong end of IMPL (fastdds_bare | coop)", &pong);
  try {
    if (!parser.parse(argc, argv)) {
      std::fputs(parser.usage().c_str(), stdout);
      return 0;
    }
  } catch (const runtime::OptionError& e) {
    std::fprintf(stderr, "coopctl bench: error: %s\n", e.what());
    return 2;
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
  if (!pong.empty()) {
    return run_pong(pong, domain, profile);
  }
  if (rate < 0.0 || (rate > 0.0 && (rate < 1.0 || rate > 20000.0))) {
    std::fprintf(stderr, "coopctl bench: error: --rate must be within 1..20000 Hz\n");
    return 2;
  }

  // The network rule: every byte stays in a namespace that has nothing but lo.
  std::string network = "the caller's network namespace (lo only)";
  std::string others;
  if (!network_is_loopback_only(&others)) {
    const std::string why = enter_loopback_namespace();
    if (!why.empty()) {
      spdlog::error(
          "coopctl bench: refusing to run: this network namespace has interfaces other than lo "
          "({}) and a fresh one cannot be made ({}); run as root, or inside 'unshare -n'",
          others, why);
      return 1;
    }
    network = "a fresh network namespace (lo only)";
    if (!network_is_loopback_only(&others)) {
      spdlog::error("coopctl bench: refusing to run: interfaces other than lo ({}) after unshare",
                    others);
      return 1;
    }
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
    const auto r = run_probe(c, impl);
    results.insert(results.end(), r.begin(), r.end());
  }
  // Rows grouped by rate, then QoS, then implementation.
  std::vector<Result> ordered;
  for (double r : c.rates) {
    for (const QosVariant& q : kQos) {
      for (const char* impl : {"ddsperf", "fastdds_bare", "coop"}) {
        for (const Result& x : results) {
          if (x.rate_hz == r && x.qos == q.name && x.impl == impl) ordered.push_back(x);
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
