#include "coop/dds/agent.hpp"

#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include <spdlog/spdlog.h>

#include "coop/runtime/clock.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/rate_loop.hpp"
#include "coop/runtime/realtime.hpp"

namespace coop::dds {

namespace {
const char* state_name(AgentState s) {
  switch (s) {
    case AGENT_STARTING:
      return "starting";
    case AGENT_RUNNING:
      return "running";
    case AGENT_DEGRADED:
      return "degraded";
    case AGENT_SAFE:
      return "safe";
    case AGENT_STOPPING:
      return "stopping";
  }
  return "?";
}
}  // namespace

AgentContext::AgentContext(std::string name, std::string role, Participant& participant,
                           runtime::StopFlag& stop, const CommonOptions& options)
    : name_(std::move(name)),
      role_(std::move(role)),
      participant_(participant),
      stop_(stop),
      options_(options),
      status_period_s_(options.status_rate_hz > 0.0 ? 1.0 / options.status_rate_hz : 0.0),
      status_writer_(participant, topics::kAgentStatus),
      start_ns_(runtime::wall_time_ns()) {
  if (status_period_s_ > 0.0) {
    thread_ = std::thread([this] { status_thread(); });
  }
}

AgentContext::~AgentContext() {
  status_stop_.request();
  MatchSignal::instance().wake();
  if (thread_.joinable()) {
    thread_.join();
  }
}

void AgentContext::run_loop(double rate_hz, const std::function<void()>& fn,
                            double max_catch_up_s) {
  runtime::RateLoop loop(rate_hz, max_catch_up_s);
  skip_ticks_ = 0;
  while (loop.wait_next(stop_)) {
    fn();
    if (skip_ticks_ > 0) {
      loop.skip(skip_ticks_);
      skip_ticks_ = 0;
    }
    overruns_.store(loop.overruns());
    catch_ups_.store(loop.caught_up());
    loop_rate_hz_.store(loop.measured_rate_hz());
  }
}

void AgentContext::set_state(AgentState state, const std::string& detail) {
  bool changed = false;
  if (state == AGENT_RUNNING) {
    ever_running_.store(true);
  }
  {
    std::lock_guard<std::mutex> lock(status_mutex_);
    changed = state != state_ || detail != detail_;
    state_ = state;
    detail_ = detail;
  }
  if (changed) {
    const auto level = (state == AGENT_DEGRADED || state == AGENT_SAFE) ? spdlog::level::warn
                                                                        : spdlog::level::info;
    spdlog::log(level, "state {}{}{}", state_name(state), detail.empty() ? "" : ": ", detail);
    publish_status();
  }
}

void AgentContext::set_detail(const std::string& detail) {
  std::lock_guard<std::mutex> lock(status_mutex_);
  detail_ = detail;
}

void AgentContext::publish_status() {
  std::lock_guard<std::mutex> lock(status_mutex_);
  AgentStatus s;
  const std::int64_t now = runtime::wall_time_ns();
  s.header().sim_time_s(sim_time_s_.load());
  s.agent(name_);
  s.role(role_);
  s.robot_id(robot_id_.load());
  s.state(state_);
  s.detail(detail_.substr(0, 95));
  s.pid(static_cast<std::uint32_t>(getpid()));
  s.uptime_s(static_cast<double>(now - start_ns_) * 1e-9);
  s.loop_rate_hz(loop_rate_hz_.load());
  s.loop_overruns(overruns_.load());
  s.loop_catch_ups(catch_ups_.load());
  s.rejected_inputs(rejected_.load());
  s.stale_events(stale_.load());
  s.writers(matches_.writers);
  s.readers(matches_.readers);
  s.matched_readers(matches_.matched_readers);
  s.matched_writers(matches_.matched_writers);
  s.qos_mismatches(static_cast<std::uint32_t>(participant_.peers().mismatches()));
  published_matches_ = matches_;
  status_writer_.write(s);
  last_publish_ns_.store(now);
}

namespace {

std::atomic<int> g_teardown_exit_code{0};
char g_teardown_message[128] = "teardown limit reached";
std::size_t g_teardown_message_size = 0;

extern "C" void on_teardown_alarm(int) {
  // Async-signal-safe only: write(2) and _exit(2).
  (void)!::write(STDERR_FILENO, g_teardown_message, g_teardown_message_size);
  ::_exit(g_teardown_exit_code.load());
}

}  // namespace

void set_teardown_exit_code(int code) { g_teardown_exit_code.store(code); }

void arm_teardown_alarm(double limit_s) {
  if (!(limit_s > 0.0)) {
    return;
  }
  static std::once_flag installed;
  std::call_once(installed, [] {
    struct sigaction action {};
    action.sa_handler = on_teardown_alarm;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGALRM, &action, nullptr);
  });
  g_teardown_message_size = static_cast<std::size_t>(std::max(
      0, std::snprintf(g_teardown_message, sizeof(g_teardown_message),
                       "still not ended %.0f s after the stop (stuck in teardown, e.g. Fast DDS "
                       "deleting its entities): exiting now\n",
                       limit_s)));
  g_teardown_message_size = std::min(g_teardown_message_size, sizeof(g_teardown_message) - 1);
  itimerval timer{};
  timer.it_value.tv_sec = static_cast<time_t>(limit_s);
  timer.it_value.tv_usec =
      static_cast<suseconds_t>((limit_s - static_cast<double>(timer.it_value.tv_sec)) * 1e6);
  ::setitimer(ITIMER_REAL, &timer, nullptr);
}

void disarm_teardown_alarm() {
  itimerval off{};
  ::setitimer(ITIMER_REAL, &off, nullptr);
}

void AgentContext::status_thread() {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(status_period_s_));
  // A change of the matches is published at most every 10 ms (the last one of a burst too).
  constexpr auto kMatchHoldOff = std::chrono::milliseconds(10);
  // Counted here only, holding no lock: the match statuses take the endpoints' own mutexes,
  // which Fast DDS holds while it runs our callbacks (which may publish a status).
  const auto recount = [this] {
    const MatchCounts counts = count_matches(participant_);
    std::lock_guard<std::mutex> lock(status_mutex_);
    matches_ = counts;
    return matches_ != published_matches_;
  };
  auto next = Clock::now();
  auto earliest = next;
  bool pending = true;
  bool teardown_armed = false;
  std::uint64_t seen = 0;
  auto& signal = MatchSignal::instance();
  for (;;) {
    const auto deadline = pending ? std::min(next, earliest) : next;
    if (signal.wait(&seen, deadline, [this] { return status_stop_.requested(); })) {
      pending = true;
    }
    if (status_stop_.requested()) {
      return;
    }
    if (!teardown_armed && stop_.requested()) {
      teardown_armed = true;
      arm_teardown_alarm(options_.teardown_limit_s);  // AgentRunner::set_teardown_limit
    }
    const auto now = Clock::now();
    if (pending && now >= earliest) {
      pending = false;
      if (recount()) {
        publish_status();
        earliest = now + kMatchHoldOff;
      }
    }
    if (now >= next) {
      next += period;
      const double since_s =
          static_cast<double>(runtime::wall_time_ns() - last_publish_ns_.load()) * 1e-9;
      if (since_s >= 0.5 * status_period_s_) {
        recount();
        publish_status();
      }
    }
  }
}

AgentRunner::AgentRunner(std::string program, std::string role, std::string summary)
    : program_(std::move(program)),
      role_(std::move(role)),
      default_name_(role_),
      parser_(program_, std::move(summary)) {
  parser_.add("domain", "DDS domain id (0..232)", &common_.domain);
  parser_.add("profile", "participant profile name (default $COOP_PROFILE or coop_local)",
              &common_.profile);
  parser_.add("profiles-file",
              "Fast DDS XML profiles file (default $COOP_PROFILES_FILE or the "
              "shipped core/dds/profiles/coop_profiles.xml)",
              &common_.profiles_file);
  parser_.add("log-level", "trace|debug|info|warn|error|off", &common_.log_level);
  parser_.add("name", "agent name on the bus (default: the role)", &common_.name);
  parser_.add("status-rate", "coop/status publication rate, Hz (0 = only on change)",
              &common_.status_rate_hz);
  parser_.add("time-mode", "realtime (paced by the wall clock) | lockstep (paced by coop_sim)",
              &common_.time_mode);
  parser_.add("lockstep-after",
              "lockstep: comma-separated agents whose outputs of a tick this agent consumes in "
              "the same tick",
              &common_.lockstep_after);
  parser_.add("lockstep-timeout", "lockstep: longest wait for one tick's inputs, s",
              &common_.lockstep_timeout_s);
  parser_.add_flag("exit-with-parent", "exit when the parent process exits (used by coopctl)",
                   &common_.exit_with_parent);
  parser_.add("qos",
              "endpoint QoS over the XML profiles, e.g. reliability=reliable,depth=8,"
              "deadline_scale=2,lease_ms=500,transport=udp,preset=NAME (default $COOP_QOS)",
              &common_.qos);
  parser_.add("rt-priority",
              "SCHED_FIFO at this priority (1..98) for every thread of the process, set before "
              "DDS starts (needs root, CAP_SYS_NICE or an rtprio limit); 0: the normal policy",
              &common_.rt_priority);
  parser_.add("cpus",
              "CPUs every thread of the process may run on (1, 0-1, 0,2-3), set before DDS "
              "starts; default: the ones it was started with",
              &common_.cpus);
}

int AgentRunner::run(int argc, char** argv, const std::function<int(AgentContext&)>& body) {
  try {
    if (!parser_.parse(argc, argv)) {
      std::fputs(parser_.usage().c_str(), stdout);
      return 0;
    }
  } catch (const runtime::OptionError& e) {
    std::fprintf(stderr, "%s: error: %s\n", program_.c_str(), e.what());
    return 2;
  }
  const auto level = runtime::parse_log_level(common_.log_level);
  if (!level) {
    std::fprintf(stderr,
                 "%s: error: --log-level '%s' is not one of trace|debug|info|warn|error|off\n",
                 program_.c_str(), common_.log_level.c_str());
    return 2;
  }
  if (!std::isfinite(common_.status_rate_hz) || common_.status_rate_hz < 0.0 ||
      common_.status_rate_hz > 1000.0) {
    std::fprintf(stderr, "%s: error: --status-rate must be in [0, 1000]\n", program_.c_str());
    return 2;
  }
  if (common_.time_mode != "realtime" && common_.time_mode != "lockstep") {
    std::fprintf(stderr, "%s: error: --time-mode '%s' is not realtime or lockstep\n",
                 program_.c_str(), common_.time_mode.c_str());
    return 2;
  }
  if (!(common_.lockstep_timeout_s > 0.0 && common_.lockstep_timeout_s <= 3600.0)) {
    std::fprintf(stderr, "%s: error: --lockstep-timeout must be in (0, 3600] s\n",
                 program_.c_str());
    return 2;
  }
  if (common_.rt_priority < 0 || common_.rt_priority > runtime::kMaxFifoPriority) {
    std::fprintf(stderr, "%s: error: --rt-priority must be in 0..%d\n", program_.c_str(),
                 runtime::kMaxFifoPriority);
    return 2;
  }
  if (!common_.cpus.empty()) {
    try {
      runtime::parse_cpu_list(common_.cpus);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "%s: error: --cpus: %s\n", program_.c_str(), e.what());
      return 2;
    }
  }
  runtime::QosSettings qos;
  try {
    if (common_.qos.empty()) {
      const char* env = std::getenv("COOP_QOS");
      common_.qos = env != nullptr ? env : "";
    }
    qos = runtime::resolve_qos_settings(runtime::parse_qos_settings(common_.qos));
  } catch (const runtime::QosSettingsError& e) {
    std::fprintf(stderr, "%s: error: --qos: %s\n", program_.c_str(), e.what());
    return 2;
  }
  if (!qos.transport.empty()) {
    const std::string from_transport = runtime::transport_profile(qos.transport);
    if (common_.profile.empty()) {
      common_.profile = from_transport;
    } else if (common_.profile != from_transport) {
      std::fprintf(
          stderr, "%s: error: --qos transport=%s means profile '%s', but --profile is '%s'\n",
          program_.c_str(), qos.transport.c_str(), from_transport.c_str(), common_.profile.c_str());
      return 2;
    }
  }
  const std::string name = common_.name.empty() ? default_name_ : common_.name;
  if (name.size() > 31) {
    std::fprintf(stderr, "%s: error: --name '%s' is longer than 31 characters\n", program_.c_str(),
                 name.c_str());
    return 2;
  }
  // Before any thread exists (the logger's, Fast DDS's): they inherit the policy and the CPUs.
  if (const std::string e = runtime::set_fifo_priority(common_.rt_priority); !e.empty()) {
    std::fprintf(stderr, "%s: start-up failed: --rt-priority: %s\n", program_.c_str(), e.c_str());
    return 1;
  }
  if (const std::string e = runtime::set_cpu_affinity(common_.cpus); !e.empty()) {
    std::fprintf(stderr, "%s: start-up failed: --cpus: %s\n", program_.c_str(), e.c_str());
    return 1;
  }
  runtime::setup_logging(name, *level);
  route_fastdds_log_to_spdlog();
  if (common_.exit_with_parent && !runtime::exit_with_parent()) {
    std::fprintf(stderr, "%s: start-up failed: parent process already exited\n", program_.c_str());
    return 1;
  }

  runtime::StopFlag stop;
  // Before any DDS thread exists (they inherit the block); armed on this thread once they do,
  // so SIGINT/SIGTERM need no thread of their own.
  runtime::SignalStopper stopper(stop, runtime::SignalStopper::Mode::kHandler);
  // A shared-memory transport stuck for good (set_shm_wedge_handler): stop, and exit
  // kExitShmStuck. Set
  // before the participant exists, removed on every way out of here.
  std::atomic<bool> wedged{false};
  set_teardown_exit_code(0);
  set_shm_wedge_handler([&wedged, &stop] {
    wedged.store(true);
    set_teardown_exit_code(1);
    stop.request();
  });
  struct WedgeHandlerGuard {
    ~WedgeHandlerGuard() { set_shm_wedge_handler(nullptr); }
  } wedge_guard;
  std::unique_ptr<Participant> participant;
  try {
    participant = std::make_unique<Participant>(
        ParticipantOptions{common_.domain, common_.profile, common_.profiles_file, name});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: start-up failed: %s\n", program_.c_str(), e.what());
    return 1;
  }
  // The teardown limit (set_teardown_limit) is disarmed on every way out of here.
  struct TeardownAlarmGuard {
    ~TeardownAlarmGuard() { disarm_teardown_alarm(); }
  } teardown_guard;
  if (common_.time_mode == "lockstep") {
    participant->set_endpoint_profile_suffix("_lockstep");
  }
  participant->set_qos_settings(qos);
  if (!qos.empty()) {
    spdlog::info("endpoint QoS: {} (--qos {})", runtime::describe_qos_settings(qos), common_.qos);
    if (common_.time_mode == "lockstep" && qos.reliable == std::optional<bool>(false)) {
      spdlog::warn(
          "--qos reliability=best_effort in lockstep: a lost sample holds its tick until "
          "--lockstep-timeout");
    }
  }
  spdlog::info(
      "started: role {}, domain {}, participant id {}, profile '{}', {} time, pid {}, {}, CPUs {}",
      role_, common_.domain, participant->participant_id(), participant->profile(),
      common_.time_mode, getpid(), runtime::describe_scheduling(),
      runtime::describe_cpu_affinity());

  int rc = 0;
  {
    std::unique_ptr<AgentContext> ctx;
    try {
      ctx = std::make_unique<AgentContext>(name, role_, *participant, stop, common_);
      stopper.arm_here();
      rc = body(*ctx);
    } catch (const std::exception& e) {
      // One line on stderr, whether set-up or the run failed.
      std::fprintf(stderr, "%s: %s: %s\n", program_.c_str(),
                   ctx == nullptr || !ctx->ever_running() ? "start-up failed" : "failed", e.what());
      rc = 1;
    }
    if (ctx != nullptr) {
      ctx->set_state(AGENT_STOPPING);
    }
  }
  arm_teardown_alarm(common_.teardown_limit_s);  // the participant's deletion too
  participant.reset();
  if (wedged.load()) {
    spdlog::error(
        "stopped: this process's shared-memory transport was stuck (see the error above); exit "
        "code {}, so that a restart gets a fresh participant id and port",
        kExitShmStuck);
    rc = kExitShmStuck;
  }
  const int sig = stopper.received_signal();
  spdlog::info("stopped{}{} (exit code {})", sig != 0 ? " on " : "", sig != 0 ? strsignal(sig) : "",
               rc);
  return rc;
}

}  // namespace coop::dds
