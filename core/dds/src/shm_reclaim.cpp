#include "coop/dds/shm_reclaim.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

namespace coop::dds {
namespace {

/// Whether some process holds a flock on `path` (Fast DDS's robust locks are flocks); false if
/// the file does not exist.
bool locked(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return false;
  }
  bool held = false;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    held = errno == EWOULDBLOCK;
  } else {
    ::flock(fd, LOCK_UN);
  }
  ::close(fd);
  return held;
}

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) {
    return names;
  }
  while (const dirent* e = ::readdir(d)) {
    names.emplace_back(e->d_name);
  }
  ::closedir(d);
  return names;
}

}  // namespace

ShmUsage shm_usage(const std::string& dir) {
  ShmUsage u;
  for (const std::string& name : list_dir(dir)) {
    struct stat st {};
    if (::lstat((dir + "/" + name).c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      ++u.files;
      u.bytes += static_cast<std::uint64_t>(st.st_size);
    }
  }
  return u;
}

bool shm_reclaim_enabled() {
  const char* env = std::getenv("COOP_SHM_RECLAIM");
  return env == nullptr || std::strcmp(env, "0") != 0;
}

namespace {

/// Calls `line(pid, text)` for every line of /proc/<pid>/maps that names a file under `prefix`,
/// for the processes whose maps this user may read and whose pushes matter: this user's (every
/// process's as root). Shared-memory files are their creator's, mode 0644: only that user (or
/// root) can write to them.
template <class F>
void scan_maps(const std::string& prefix, F&& line) {
  const uid_t me = ::geteuid();
  for (const std::string& pid : list_dir("/proc")) {
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    struct stat st {};
    if (::stat(("/proc/" + pid).c_str(), &st) != 0 || (me != 0 && st.st_uid != me)) {
      continue;
    }
    std::ifstream maps("/proc/" + pid + "/maps");  // a process that just exited has none
    for (std::string text; std::getline(maps, text);) {
      const auto at = text.find(prefix);
      if (at != std::string::npos) {
        line(std::stoi(pid), text, at + prefix.size());
      }
    }
  }
}

}  // namespace

std::set<int> mapped_shm_ports(const std::string& shm_dir) {
  std::set<int> ports;
  scan_maps(shm_dir + "/fastrtps_port", [&](int, const std::string& line, std::size_t digits) {
    const auto end = line.find_first_not_of("0123456789", digits);
    if (end == digits || (end != std::string::npos && line[end] != ' ')) {
      return;  // another file (a longer name), not a port
    }
    ports.insert(std::stoi(line.substr(digits, end - digits)));
  });
  return ports;
}

std::set<int> fastdds_shm_users(const std::string& shm_dir) {
  std::set<int> users;
  const int self = static_cast<int>(::getpid());
  scan_maps(shm_dir + "/fastrtps_", [&](int pid, const std::string&, std::size_t) {
    if (pid != self) {
      users.insert(pid);
    }
  });
  return users;
}

bool clean_dead_shm_when_alone(std::string* why) {
  const std::set<int> users = fastdds_shm_users("/dev/shm");
  if (!users.empty()) {
    *why = std::to_string(users.size()) + " other process(es) use Fast DDS shared memory (pid " +
           std::to_string(*users.begin()) + (users.size() > 1 ? ", ..." : "") + ")";
    return false;
  }
  if (std::system("fastdds shm clean >/dev/null 2>&1") != 0) {
    *why = "'fastdds shm clean' failed or is not installed";
    return false;
  }
  return true;
}

int remove_shm_port(const std::string& shm_dir, int port) {
  const std::string p = std::to_string(port);
  int removed = 0;
  for (const std::string& name :
       {"fastrtps_port" + p, "fastrtps_port" + p + "_el", "sem.fastrtps_port" + p + "_mutex"}) {
    removed += ::unlink((shm_dir + "/" + name).c_str()) == 0 ? 1 : 0;
  }
  return removed;
}

bool shm_port_free(const std::string& shm_dir, int port) {
  return !locked(shm_dir + "/fastrtps_port" + std::to_string(port) + "_el");
}

}  // namespace coop::dds
