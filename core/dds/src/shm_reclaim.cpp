#include "coop/dds/shm_reclaim.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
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

bool shm_port_free(const std::string& shm_dir, int port) {
  return !locked(shm_dir + "/fastrtps_port" + std::to_string(port) + "_el");
}

}  // namespace coop::dds
