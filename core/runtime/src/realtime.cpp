#include "coop/runtime/realtime.hpp"

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <cstring>
#include <thread>

namespace coop::runtime {

std::string set_fifo_priority(int priority) {
  if (priority == 0) {
    return "";
  }
  if (priority < 1 || priority > kMaxFifoPriority) {
    return "priority " + std::to_string(priority) + " is not in 1.." +
           std::to_string(kMaxFifoPriority) + " (0: the normal policy)";
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    return "";
  }
  std::string why = "SCHED_FIFO priority " + std::to_string(priority) + ": " + std::strerror(rc);
  if (rc == EPERM) {
    why += " (needs root, CAP_SYS_NICE, or an rtprio limit of at least " +
           std::to_string(priority) + " in /etc/security/limits.conf)";
  }
  return why;
}

std::string can_set_fifo_priority(int priority) {
  std::string why;
  std::thread probe([&] { why = set_fifo_priority(priority); });
  probe.join();
  return why;
}

std::string describe_scheduling() {
  int policy = 0;
  sched_param param{};
  if (pthread_getschedparam(pthread_self(), &policy, &param) != 0) {
    return "unknown";
  }
  const char* name = policy == SCHED_FIFO    ? "SCHED_FIFO"
                     : policy == SCHED_RR    ? "SCHED_RR"
                     : policy == SCHED_OTHER ? "SCHED_OTHER"
                     : policy == SCHED_BATCH ? "SCHED_BATCH"
                     : policy == SCHED_IDLE  ? "SCHED_IDLE"
                                             : "other";
  return std::string(name) + " " + std::to_string(param.sched_priority);
}

}  // namespace coop::runtime
