#include "supervisor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "coop/runtime/rejoin.hpp"

namespace coop::coopctl {

Supervisor::Supervisor(std::string log_dir, int max_restarts,
                       std::chrono::milliseconds restart_delay)
    : log_dir_(std::move(log_dir)), max_restarts_(max_restarts), restart_delay_(restart_delay) {}

Supervisor::~Supervisor() { stop_all(std::chrono::milliseconds(2000)); }

std::string self_executable() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) {
    throw std::runtime_error("cannot resolve /proc/self/exe (is /proc mounted?)");
  }
  buf[n] = '\0';
  return buf;
}

std::string Supervisor::log_path(const std::string& name) const {
  return log_dir_ + "/" + name + ".log";
}

pid_t spawn_child(const std::vector<std::string>& argv, const std::string& log,
                  const SpawnOptions& options) {
  if (argv.empty()) {
    throw std::invalid_argument("spawn_child: no program");
  }
  std::vector<std::string> args = argv;
  std::vector<char*> argp;
  for (std::string& a : args) argp.push_back(a.data());
  argp.push_back(nullptr);
  std::vector<std::string> env_storage;
  for (char** e = environ; *e != nullptr; ++e) env_storage.emplace_back(*e);
  env_storage.insert(env_storage.end(), options.env.begin(), options.env.end());
  std::vector<char*> envp;
  for (std::string& e : env_storage) envp.push_back(e.data());
  envp.push_back(nullptr);
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (options.append_log ? O_APPEND : O_TRUNC);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    if (options.own_process_group) setpgid(0, 0);
    const int fd = open(log.c_str(), flags, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);  // dup2 clears O_CLOEXEC on the copies
      dup2(fd, STDERR_FILENO);
    }
    if (options.clear_signal_mask) {
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
    }
    execve(argp[0], argp.data(), envp.data());
    _exit(127);
  }
  return pid;
}

pid_t Supervisor::spawn(const ProcessSpec& spec, bool restart) {
  if (spec.argv.empty() || access(spec.argv[0].c_str(), X_OK) != 0) {
    throw std::runtime_error("cannot start " + spec.name + ": '" +
                             (spec.argv.empty() ? std::string() : spec.argv[0]) +
                             "' is not an executable (was the build complete?)");
  }
  SpawnOptions o;
  o.own_process_group = true;  // Ctrl-C reaches coopctl only; it stops the team in order
  o.clear_signal_mask = true;
  o.append_log = true;  // a restart goes on in the same log
  if (restart) {
    o.env.push_back(std::string(runtime::kRejoinEnv) + "=1");
  }
  return spawn_child(spec.argv, log_path(spec.name), o);
}

void Supervisor::start(const ProcessSpec& spec) {
  Child& c = children_[spec.name];
  c.spec = spec;
  c.pid = spawn(spec, false);
  c.running = true;
  notes_.push_back({"start", spec.name, "pid " + std::to_string(c.pid)});
}

std::vector<ExitEvent> Supervisor::poll() {
  std::vector<ExitEvent> events;
  const auto now = std::chrono::steady_clock::now();
  for (auto& [name, c] : children_) {
    if (c.restart_pending && now >= c.restart_at) {
      c.restart_pending = false;
      c.pid = spawn(c.spec, true);
      c.running = true;
      notes_.push_back(
          {"restart", name,
           "pid " + std::to_string(c.pid) + " (restart " + std::to_string(c.restarts) + ")"});
      continue;
    }
    if (c.cont_at && now >= *c.cont_at) {
      c.cont_at.reset();
      if (c.running && c.stopped && ::kill(c.pid, SIGCONT) == 0) {
        c.stopped = false;
        notes_.push_back({"fault", name, "SIGCONT (end of the injected stop)"});
      }
    }
    if (!c.running) {
      continue;
    }
    int status = 0;
    if (waitpid(c.pid, &status, WNOHANG) != c.pid) {
      continue;
    }
    c.running = false;
    ExitEvent e;
    e.name = name;
    e.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    c.stopped = false;
    c.cont_at.reset();
    const bool forced = c.forced_restart.has_value();
    if (forced || (c.spec.restart && e.code != 0 && c.restarts < max_restarts_)) {
      ++c.restarts;
      const auto delay = forced ? *c.forced_restart : restart_delay_;
      if (delay.count() <= 0) {
        c.pid = spawn(c.spec, true);
        c.running = true;
        notes_.push_back(
            {"restart", name,
             "pid " + std::to_string(c.pid) + " (restart " + std::to_string(c.restarts) + ")"});
      } else {
        c.restart_pending = true;
        c.restart_at = now + delay;
      }
      e.restarted = true;
    }
    c.forced_restart.reset();
    notes_.push_back({"exit", name,
                      "exit code " + std::to_string(e.code) +
                          (e.restarted ? ", restart scheduled" : ", not restarted")});
    events.push_back(e);
  }
  return events;
}

std::map<std::string, int> Supervisor::stop_all(std::chrono::milliseconds grace) {
  std::map<std::string, int> codes;
  for (auto& [name, c] : children_) {
    c.restart_pending = false;
  }
  for (auto& [name, c] : children_) {
    if (c.running) {
      ::kill(c.pid, SIGTERM);
      if (c.stopped) {
        ::kill(c.pid, SIGCONT);  // a stopped process handles SIGTERM only once continued
      }
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + grace;
  for (;;) {
    bool any = false;
    for (auto& [name, c] : children_) {
      if (!c.running) {
        continue;
      }
      int status = 0;
      if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.running = false;
        codes[name] = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      } else {
        any = true;
      }
    }
    if (!any) {
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      for (auto& [name, c] : children_) {
        if (c.running) {
          ::kill(c.pid, SIGKILL);
          int status = 0;
          waitpid(c.pid, &status, 0);
          c.running = false;
          codes[name] = 128 + SIGKILL;
        }
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return codes;
}

bool Supervisor::signal(const std::string& name, int sig) {
  const auto it = children_.find(name);
  if (it == children_.end() || !it->second.running) {
    return false;
  }
  return ::kill(it->second.pid, sig) == 0;
}

bool Supervisor::inject(const std::string& name, int sig,
                        std::optional<std::chrono::milliseconds> restart_after,
                        const std::string& why) {
  const auto it = children_.find(name);
  if (it == children_.end() || !it->second.running) {
    return false;
  }
  Child& c = it->second;
  if (::kill(c.pid, sig) != 0) {
    return false;
  }
  std::string detail = std::string(sigabbrev(sig)) + " to pid " + std::to_string(c.pid);
  if (sig == SIGSTOP) {
    c.stopped = true;
    if (restart_after) {
      c.cont_at = std::chrono::steady_clock::now() + *restart_after;
      detail += ", SIGCONT after " + std::to_string(restart_after->count()) + " ms";
    }
  } else if (sig == SIGCONT) {
    c.stopped = false;
    c.cont_at.reset();
  } else {
    c.forced_restart = restart_after;
    if (restart_after) {
      detail += ", restart " + std::to_string(restart_after->count()) + " ms after its exit";
    }
  }
  notes_.push_back({"fault", name, detail + (why.empty() ? "" : " (" + why + ")")});
  return true;
}

const char* Supervisor::sigabbrev(int sig) {
  switch (sig) {
    case SIGKILL:
      return "SIGKILL";
    case SIGTERM:
      return "SIGTERM";
    case SIGSTOP:
      return "SIGSTOP";
    case SIGCONT:
      return "SIGCONT";
    default:
      return "signal";
  }
}

std::vector<SupervisorNote> Supervisor::take_notes() {
  std::vector<SupervisorNote> out;
  out.swap(notes_);
  return out;
}

pid_t Supervisor::pid(const std::string& name) const {
  const auto it = children_.find(name);
  return it != children_.end() && it->second.running ? it->second.pid : -1;
}

bool Supervisor::running(const std::string& name) const {
  const auto it = children_.find(name);
  return it != children_.end() && it->second.running;
}

std::size_t Supervisor::running_count() const {
  std::size_t n = 0;
  for (const auto& [name, c] : children_) {
    n += c.running ? 1 : 0;
  }
  return n;
}

int Supervisor::restarts(const std::string& name) const {
  const auto it = children_.find(name);
  return it == children_.end() ? 0 : it->second.restarts;
}

std::string Supervisor::last_log_line(const std::string& name) const {
  std::ifstream in(log_path(name));
  std::string line;
  std::string last;
  std::string reason;  // a process's own one-line failure reason beats its last log line
  while (std::getline(in, line)) {
    if (!line.empty()) {
      last = line;
      if (line.find("failed") != std::string::npos || line.find("error") != std::string::npos) {
        reason = line;
      }
    }
  }
  return reason.empty() ? last : reason;
}

}  // namespace coop::coopctl
