#include "process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <thread>

#ifndef COOP_BIN_DIR
#error "COOP_BIN_DIR must be defined"
#endif

namespace coop::testing {

std::string bin(const std::string& relative) { return std::string(COOP_BIN_DIR) + "/" + relative; }

namespace {}  // namespace

Process::Process(std::vector<std::string> argv, std::map<std::string, std::string> env) {
  char dir_template[] = "/tmp/coop-test-XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (dir == nullptr) {
    throw std::runtime_error("mkdtemp failed");
  }
  out_path_ = std::string(dir) + "/stdout";
  err_path_ = std::string(dir) + "/stderr";
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) {
    throw std::runtime_error("fork failed");
  }
  if (pid_ == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) {
      _exit(127);
    }
    const int out = open(out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    for (const auto& [k, v] : env) {
      setenv(k.c_str(), v.c_str(), 1);
    }
    std::vector<char*> args;
    for (auto& a : argv) {
      args.push_back(a.data());
    }
    args.push_back(nullptr);
    // The test runner may block signals; children must start with a clean mask.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
}

Process::~Process() {
  if (running()) {
    ::kill(pid_, SIGKILL);
    wait(std::chrono::milliseconds(2000));
  }
}

bool Process::running() {
  if (exit_code_) {
    return false;
  }
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

void Process::signal(int sig) { ::kill(pid_, sig); }

std::optional<int> Process::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return std::nullopt;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return exit_code_;
}

std::string Process::stdout_text() const { return read_file(out_path_); }
std::string Process::stderr_text() const { return read_file(err_path_); }

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string write_scenario_file(const std::string& tag, const std::string& text) {
  const std::string path = "/tmp/coop-" + tag + "-" + std::to_string(getpid()) + ".txtpb";
  std::ofstream(path) << text;
  return path;
}

namespace {
/// Pids whose command line contains `needle` (and not `except`, when given).
std::vector<pid_t> processes_with(const std::string& needle, const std::string& except) {
  std::vector<pid_t> out;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string cmdline = read_file((entry.path() / "cmdline").string());
    if (cmdline.find(needle) != std::string::npos &&
        (except.empty() || cmdline.find(except) == std::string::npos)) {
      out.push_back(static_cast<pid_t>(std::stol(pid)));
    }
  }
  return out;
}
}  // namespace

pid_t find_agent(const std::string& name, int domain) {
  const auto pids = processes_with(std::string("--name") + '\0' + name + '\0' + "--domain" + '\0' +
                                       std::to_string(domain) + '\0',
                                   "");
  return pids.empty() ? -1 : pids.front();
}

std::vector<pid_t> team_processes(int domain) {
  return processes_with(std::string("--domain") + '\0' + std::to_string(domain) + '\0', "coopctl");
}

int unique_domain() {
  // Spread over 100..199 by pid, so parallel ctest runs rarely share a domain.
  return 100 + static_cast<int>(getpid() % 100);
}

}  // namespace coop::testing
