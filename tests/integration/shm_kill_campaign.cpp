// shm_kill_campaign: measures what hundreds of kill -9's do to /dev/shm and to the participant
// ids of one domain. A live peer (this process: a participant that publishes its coop/status and
// reads everyone's) stays up while an agent (coop_monitor, which both reads coop/status and
// publishes its own) is started, checked, killed with SIGKILL and started again --kills times
// (every --term-every'th stop is a SIGTERM instead: a clean exit while the peer holds the
// process's ports, which leaves those port files without their locks).
// Each start must exchange samples with the peer in both directions: the peer receives the new
// process's status (its pid), and the new process logs the peer's status ("new agent peer").
// Prints /dev/shm files, bytes and tmpfs usage before, during and after, the participant ids the
// restarted processes claimed, and a final RESULT line for tests. Exit code 0 when every start
// was reachable and claimed an id, 1 otherwise, 2 on a bad command line, 3 if set-up failed.
//
// --private-shm (root): runs in its own mount namespace on a fresh tmpfs at /dev/shm, so the
// figures are this campaign's alone and nothing is left behind. Run it inside a network
// namespace (launch_scripts/shm_kill_campaign.sh, or ctest's isolated.sh).
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/prctl.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/shm_reclaim.hpp"
#include "coop/runtime/stop.hpp"
#include "support/process.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kShm = "/dev/shm";

struct Usage {
  std::uint64_t files = 0;
  std::uint64_t bytes = 0;
  std::uint64_t tmpfs_used = 0;  ///< statvfs: includes unlinked files still mapped by a process
};

Usage usage() {
  const coop::dds::ShmUsage u = coop::dds::shm_usage(kShm);
  Usage out{u.files, u.bytes, 0};
  struct statvfs v {};
  if (::statvfs(kShm, &v) == 0) {
    out.tmpfs_used = static_cast<std::uint64_t>(v.f_blocks - v.f_bfree) * v.f_frsize;
  }
  return out;
}

std::string kb(std::uint64_t bytes) { return std::to_string((bytes + 512) / 1024) + " kB"; }

void print_usage(const char* when, const Usage& u) {
  std::printf("  %-34s %6llu files  %10s in files  %10s tmpfs used\n", when,
              static_cast<unsigned long long>(u.files), kb(u.bytes).c_str(),
              kb(u.tmpfs_used).c_str());
}

/// The participant id `pid` claimed: the coop_participant_d<domain>_<id>.lock it holds open.
int claimed_id(pid_t pid, int domain) {
  const std::string prefix =
      std::string(kShm) + "/coop_participant_d" + std::to_string(domain) + "_";
  std::error_code ec;
  for (const auto& fd :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const std::string target = std::filesystem::read_symlink(fd.path(), ec).string();
    if (!ec && target.rfind(prefix, 0) == 0) {
      return std::atoi(target.c_str() + prefix.size());
    }
  }
  return -1;
}

/// A child with stdout + stderr in `log` (truncated), killed if this process dies.
pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

bool private_shm() {
  if (::unshare(CLONE_NEWNS) != 0) {
    std::fprintf(stderr, "shm_kill_campaign: unshare(CLONE_NEWNS): %s\n", std::strerror(errno));
    return false;
  }
  if (::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
      ::mount("tmpfs", kShm, "tmpfs", 0, "size=2g,mode=1777") != 0) {
    std::fprintf(stderr, "shm_kill_campaign: private tmpfs on /dev/shm: %s\n",
                 std::strerror(errno));
    return false;
  }
  return true;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  int kills = 300;
  int domain = 150;
  bool private_mount = false;
  double timeout_s = 10.0;
  int term_every = 10;
  std::string agent = coop::testing::bin("agents/monitor/coop_monitor");
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "shm_kill_campaign: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--kills") {
      kills = std::atoi(value().c_str());
    } else if (a == "--domain") {
      domain = std::atoi(value().c_str());
    } else if (a == "--timeout") {
      timeout_s = std::atof(value().c_str());
    } else if (a == "--term-every") {
      term_every = std::atoi(value().c_str());
    } else if (a == "--agent") {
      agent = value();
    } else if (a == "--private-shm") {
      private_mount = true;
    } else {
      std::fprintf(stderr,
                   "usage: shm_kill_campaign [--kills N] [--domain D] [--timeout S] "
                   "[--term-every K] [--agent PATH] [--private-shm]\n");
      return 2;
    }
  }
  if (kills < 1 || domain < 0 || domain > 232 || !(timeout_s > 0.0) || term_every < 0) {
    std::fprintf(stderr, "shm_kill_campaign: bad --kills, --domain, --timeout or --term-every\n");
    return 2;
  }
  // Before any thread exists (unshare(CLONE_NEWNS) refuses a multi-threaded process).
  if (private_mount && !private_shm()) {
    return 3;
  }
  spdlog::set_level(spdlog::level::warn);
  coop::dds::route_fastdds_log_to_spdlog();  // the peer's Fast DDS warnings, for diagnosis

  std::printf(
      "shm kill campaign: %d stops of %s (kill -9, every %d-th a SIGTERM) on domain %d, "
      "/dev/shm %s, id reclaim %s\n",
      kills, std::filesystem::path(agent).filename().c_str(), term_every, domain,
      private_mount ? "private (fresh tmpfs)" : "shared with the host",
      coop::dds::shm_reclaim_enabled() ? "on (dead ids reused)" : "OFF (COOP_SHM_RECLAIM=0)");
  const Usage before = usage();

  // The live peer.
  coop::runtime::StopFlag stop;
  coop::dds::CommonOptions options;
  options.domain = domain;
  options.status_rate_hz = 20.0;
  coop::dds::Participant participant(coop::dds::ParticipantOptions{domain, "", "", "peer"});
  coop::dds::AgentContext peer("peer", "monitor", participant, stop, options);
  peer.set_state(coop::AGENT_RUNNING);
  std::mutex mutex;
  std::set<std::uint32_t> heard_pids;
  coop::dds::Reader<coop::AgentStatus> reader(
      participant, coop::dds::topics::kAgentStatus,
      [&](const coop::AgentStatus& s, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard<std::mutex> lock(mutex);
        heard_pids.insert(s.pid());
      });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const Usage with_peer = usage();

  const std::string log = "/tmp/coop-shm-campaign-" + std::to_string(::getpid()) + ".log";
  const std::vector<std::string> args = {
      agent,      "--domain", std::to_string(domain), "--name", "victim", "--status-rate", "20",
      "--period", "0.05",     "--log-level",          "info"};
  // One start: waits until the process and the peer heard each other. Returns the time it took
  // (s), or a negative value on timeout.
  const auto start_and_check = [&](pid_t& pid) {
    const auto t0 = Clock::now();
    pid = spawn(args, log);
    const auto deadline = t0 + std::chrono::duration<double>(timeout_s);
    bool heard = false;
    bool heard_back = false;
    while (Clock::now() < deadline && !(heard && heard_back)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      {
        std::lock_guard<std::mutex> lock(mutex);
        heard = heard_pids.count(static_cast<std::uint32_t>(pid)) != 0;
      }
      heard_back =
          heard_back || coop::testing::read_file(log).find("new agent peer") != std::string::npos;
    }
    const double took = std::chrono::duration<double>(Clock::now() - t0).count();
    return heard && heard_back ? took : -took;
  };

  Usage max_usage = with_peer;
  std::vector<double> times;
  std::map<int, int> claims;  // id -> times claimed
  int unreachable = 0;
  int no_id = 0;
  int reused = 0;
  const int report_every = std::max(1, kills / 6);
  std::printf("/dev/shm (files, bytes of the files, tmpfs blocks in use):\n");
  print_usage("before (nothing running)", before);
  print_usage("the peer alone", with_peer);
  const auto campaign_start = Clock::now();
  for (int k = 1; k <= kills; ++k) {
    pid_t pid = -1;
    const double took = start_and_check(pid);
    const int id = claimed_id(pid, domain);
    if (took < 0.0) {
      ++unreachable;
      std::printf("  start %d (pid %d, id %d): NOT reachable within %.1f s; its log:\n%s\n", k, pid,
                  id, timeout_s, coop::testing::read_file(log).c_str());
    } else {
      times.push_back(took);
    }
    if (id < 0) {
      ++no_id;
    } else if (claims[id]++ > 0) {
      ++reused;
    }
    ::kill(pid, term_every > 0 && k % term_every == 0 ? SIGTERM : SIGKILL);
    ::waitpid(pid, nullptr, 0);
    const Usage u = usage();
    max_usage.files = std::max(max_usage.files, u.files);
    max_usage.bytes = std::max(max_usage.bytes, u.bytes);
    max_usage.tmpfs_used = std::max(max_usage.tmpfs_used, u.tmpfs_used);
    if (k % report_every == 0 || k == kills) {
      const std::string when = "after kill " + std::to_string(k);
      print_usage(when.c_str(), u);
    }
  }
  const double campaign_s = std::chrono::duration<double>(Clock::now() - campaign_start).count();
  print_usage("max during the campaign", max_usage);

  // The last restart stays up: still reachable after all those kills?
  pid_t last = -1;
  const double last_took = start_and_check(last);
  const int last_id = claimed_id(last, domain);
  const Usage after = usage();
  print_usage("last restart up (not killed)", after);
  ::kill(last, SIGTERM);
  int status = 0;
  ::waitpid(last, &status, 0);
  std::remove(log.c_str());
  const Usage after_stop = usage();
  print_usage("after it stopped (peer still up)", after_stop);

  std::printf(
      "%d kills in %.1f s; each start heard the peer and was heard in p50 %.0f ms, max %.0f "
      "ms; unreachable starts %d\n",
      kills, campaign_s, percentile(times, 0.5) * 1e3, percentile(times, 1.0) * 1e3, unreachable);
  std::printf(
      "participant ids: %zu distinct claimed, %d claims reused an id, %d starts claimed none\n",
      claims.size(), reused, no_id);
  std::printf("last restart (id %d): %s the peer in %.0f ms\n", last_id,
              last_took >= 0.0 ? "exchanged samples with" : "did NOT exchange samples with",
              std::abs(last_took) * 1e3);
  std::printf(
      "RESULT kills=%d unreachable=%d no_id=%d distinct_ids=%zu reused=%d last_reachable=%d "
      "files_peer=%llu files_max=%llu files_after=%llu bytes_peer=%llu bytes_max=%llu "
      "bytes_after=%llu tmpfs_peer=%llu tmpfs_max=%llu tmpfs_after=%llu\n",
      kills, unreachable, no_id, claims.size(), reused, last_took >= 0.0 ? 1 : 0,
      static_cast<unsigned long long>(with_peer.files),
      static_cast<unsigned long long>(max_usage.files),
      static_cast<unsigned long long>(after.files),
      static_cast<unsigned long long>(with_peer.bytes),
      static_cast<unsigned long long>(max_usage.bytes),
      static_cast<unsigned long long>(after.bytes),
      static_cast<unsigned long long>(with_peer.tmpfs_used),
      static_cast<unsigned long long>(max_usage.tmpfs_used),
      static_cast<unsigned long long>(after.tmpfs_used));
  std::fflush(stdout);
  return unreachable == 0 && no_id == 0 && last_took >= 0.0 && last_id >= 0 ? 0 : 1;
}
