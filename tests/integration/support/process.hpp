/// @file
/// Spawning and supervising real processes from tests: output to a file, signals, exit codes
/// with timeouts. Every child gets PR_SET_PDEATHSIG so a crashed test leaves no orphans.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace coop::testing {

/// Directory of the built executables, from the COOP_BIN_DIR compile definition.
std::string bin(const std::string& relative);

class Process {
 public:
  /// Starts argv[0] with the arguments; stdout and stderr go to separate files in a temp dir.
  explicit Process(std::vector<std::string> argv, std::map<std::string, std::string> env = {});
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  bool running();
  void signal(int sig);
  /// Waits for the exit; returns the exit code (128 + signal if killed) or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  std::string stdout_text() const;
  std::string stderr_text() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::string out_path_;
  std::string err_path_;
};

/// A DDS domain id unlikely to be used by a concurrently running test.
int unique_domain();

/// The whole content of a file (binary-safe); empty if it cannot be read.
std::string read_file(const std::string& path);

/// Writes `text` to /tmp/coop-<tag>-<pid>.txtpb (a scenario for a process under test) and
/// returns the path.
std::string write_scenario_file(const std::string& tag, const std::string& text);

/// The pid of the coop process started with `--name NAME --domain DOMAIN`, or -1.
pid_t find_agent(const std::string& name, int domain);

/// Every live process started with `--domain DOMAIN` except coopctl itself.
std::vector<pid_t> team_processes(int domain);

}  // namespace coop::testing
