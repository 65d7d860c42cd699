#include "kill_cmd.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/clock.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "faults.hpp"

namespace coop::coopctl {

int kill_command(int argc, char** argv) {
  int domain = 0;
  std::string profile;
  std::string signal = "KILL";
  double restart_after_s = -1.0;
  double wait_s = 5.0;
  runtime::OptionParser parser("coopctl kill ROLE[:ID]|NAME");
  parser.add("domain", "DDS domain of the team", &domain);
  parser.add("profile", "participant profile", &profile);
  parser.add("signal", "KILL | TERM | STOP | CONT", &signal);
  parser.add("restart-after", "restart it (STOP: continue it) after this many s", &restart_after_s);
  parser.add("wait", "how long to wait for the launch's answer, s", &wait_s);
  try {
    if (!parser.parse(argc, argv)) {
      std::fputs(parser.usage().c_str(), stdout);
      return 0;
    }
    signal_number(signal);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl kill: %s\n", e.what());
    return 2;
  }
  if (parser.positional().size() != 1) {
    std::fprintf(stderr, "usage: coopctl kill ROLE[:ID]|NAME [--signal S] [--restart-after S]\n");
    return 2;
  }
  dds::route_fastdds_log_to_spdlog();
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  try {
    dds::Participant participant(dds::ParticipantOptions{domain, profile, "", "coopctl_kill"});
    const auto request_id =
        static_cast<std::uint32_t>((static_cast<std::uint64_t>(getpid()) << 12) ^
                                   static_cast<std::uint64_t>(runtime::wall_time_ns() / 1000));
    const std::string tag = "request " + std::to_string(request_id);
    std::mutex mutex;
    std::optional<TeamEvent> answer;
    dds::Reader<TeamEvent> events(
        participant, dds::topics::kTeamEvents,
        [&](const TeamEvent& e, const eprosima::fastdds::dds::SampleInfo&) {
          const std::string detail = e.detail().to_string();
          if ((e.kind().to_string() == "fault" || e.kind().to_string() == "note") &&
              detail.find(tag) != std::string::npos) {
            std::lock_guard<std::mutex> lock(mutex);
            answer = e;
          }
        });
    dds::Writer<FaultRequest> writer(participant, dds::topics::kFaultRequest);
    // Wait for the launch's reader (transient local covers a reader that matches us later).
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(wait_s));
    while (writer.matched() == 0 && std::chrono::steady_clock::now() < deadline &&
           !stop.requested()) {
      stop.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
    }
    if (writer.matched() == 0) {
      std::fprintf(stderr, "coopctl kill: no coopctl launch on domain %d\n", domain);
      return 1;
    }
    FaultRequest r;
    r.request_id(request_id);
    r.target(parser.positional()[0]);
    r.signal(signal);
    r.restart_after_s(restart_after_s);
    writer.write(r);
    while (std::chrono::steady_clock::now() < deadline && !stop.requested()) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (answer) {
          break;
        }
      }
      stop.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
    }
    std::lock_guard<std::mutex> lock(mutex);
    if (!answer) {
      std::fprintf(stderr, "coopctl kill: the launch did not answer %s within %.1f s\n",
                   tag.c_str(), wait_s);
      return 1;
    }
    std::printf("%s %s at sim t %.2f s: %s\n", answer->kind().to_string().c_str(),
                answer->target().to_string().c_str(), answer->header().sim_time_s(),
                answer->detail().to_string().c_str());
    return answer->kind().to_string() == "fault" ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl kill: %s\n", e.what());
    return 1;
  }
}

}  // namespace coop::coopctl
