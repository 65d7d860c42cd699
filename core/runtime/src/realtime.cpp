#include "coop/runtime/realtime.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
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

namespace {

int parse_cpu(const std::string& list, const std::string& item, const std::string& number) {
  int cpu = -1;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), cpu);
  if (number.empty() || ec == std::errc::invalid_argument || end != number.data() + number.size()) {
    throw std::invalid_argument("CPU list '" + list + "': '" + item +
                                "' is not a CPU number or a range N-M");
  }
  if (ec == std::errc::result_out_of_range || cpu >= CPU_SETSIZE) {
    throw std::invalid_argument("CPU list '" + list + "': CPU " + number +
                                " is not below the kernel's limit, " + std::to_string(CPU_SETSIZE));
  }
  return cpu;
}

std::vector<int> cpus_of_this_thread() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
      if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
    }
  }
  return cpus;
}

}  // namespace

std::vector<int> parse_cpu_list(const std::string& text) {
  if (text.empty()) {
    throw std::invalid_argument("CPU list is empty (give CPUs as 1, 0-1 or 0,2-3)");
  }
  std::vector<int> cpus;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    if (item.empty()) {
      throw std::invalid_argument("CPU list '" + text + "' has an empty item");
    }
    const std::size_t dash = item.find('-');
    const int first = parse_cpu(text, item, item.substr(0, dash));
    const int last =
        dash == std::string::npos ? first : parse_cpu(text, item, item.substr(dash + 1));
    if (last < first) {
      throw std::invalid_argument("CPU list '" + text + "': range '" + item + "' runs backwards");
    }
    for (int cpu = first; cpu <= last; ++cpu) cpus.push_back(cpu);
    start = comma + 1;
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

std::string cpu_list_text(const std::vector<int>& cpus) {
  std::string text;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!text.empty()) text += ',';
    text += std::to_string(cpus[i]);
    if (j > i) text += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return text;
}

std::vector<int> available_cpus() {
  // The kernel gives a thread that asks for every CPU the ones it may have (online, and in its
  // cpuset); it would as silently drop the others from a narrower request.
  std::vector<int> cpus;
  std::thread probe([&] {
    cpu_set_t all;
    CPU_ZERO(&all);
    for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) CPU_SET(cpu, &all);
    if (sched_setaffinity(0, sizeof(all), &all) == 0) cpus = cpus_of_this_thread();
  });
  probe.join();
  return cpus.empty() ? cpus_of_this_thread() : cpus;
}

namespace {

/// The CPUs of `text` (sorted), or why they cannot be had: its parse error, or the first CPU this
/// process may not run on.
std::vector<int> usable_cpus(const std::string& text, std::string* why) {
  std::vector<int> wanted;
  try {
    wanted = parse_cpu_list(text);
  } catch (const std::invalid_argument& e) {
    *why = e.what();
    return {};
  }
  const std::vector<int> available = available_cpus();
  for (const int cpu : wanted) {
    if (!std::binary_search(available.begin(), available.end(), cpu)) {
      *why = "CPU " + std::to_string(cpu) +
             " is not one this process may run on here (it may: " + cpu_list_text(available) + ")";
      return {};
    }
  }
  return wanted;
}

}  // namespace

std::string can_use_cpus(const std::string& text) {
  std::string why;
  usable_cpus(text, &why);
  return why;
}

std::string set_cpu_affinity(const std::string& text) {
  if (text.empty()) {
    return "";
  }
  std::string why;
  const std::vector<int> cpus = usable_cpus(text, &why);
  if (!why.empty()) {
    return why;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) CPU_SET(cpu, &set);
  if (sched_setaffinity(0, sizeof(set), &set) != 0) {
    return "CPUs " + text + ": " + std::strerror(errno);
  }
  return "";
}

std::string describe_cpu_affinity() { return cpu_list_text(cpus_of_this_thread()); }

}  // namespace coop::runtime
