// coop_record: records every topic of the table (or --topics) into an MCAP file, as the CDR
// bytes of the wire with each type's IDL as schema. Killed at any moment, the file stays
// readable; a clean stop (SIGINT/SIGTERM) writes the summary and footer.
#include <unistd.h>

#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/step_driver.hpp"
#include "recorder.hpp"
#include "taps.hpp"

namespace coop {
const std::map<std::string, std::string>& idl_text();  // embedded by coop_add_idl_library
}

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_record", "recorder",
                                "Records every topic into an MCAP file (cdr + omgidl).");
  std::string out_path;
  std::string topics;
  runner.options().add("out", "MCAP file to write (required)", &out_path);
  std::string scenario_name;
  runner.options().add("scenario-name", "scenario name stored in the file's metadata",
                       &scenario_name);
  std::string scenario_seed;
  runner.options().add("scenario-seed", "scenario seed stored in the file's metadata",
                       &scenario_seed);
  runner.options().add("topics", "comma-separated topics to record (default: every topic)",
                       &topics);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    if (out_path.empty()) {
      throw std::invalid_argument("--out FILE.mcap is required");
    }
    coop::recorder::RecorderOptions options;
    options.run_metadata = {{"recorder", ctx.name()},
                            {"domain", std::to_string(ctx.options().domain)},
                            {"profile", ctx.participant().profile()},
                            {"time_mode", ctx.options().time_mode},
                            {"start_wall_time_ns", std::to_string(coop::runtime::wall_time_ns())},
                            {"pid", std::to_string(getpid())},
                            {"scenario", scenario_name},
                            {"seed", scenario_seed}};
    coop::recorder::Recorder recorder(out_path, coop::recorder::table_topics(topics),
                                      coop::idl_text(), options);
    {
      const auto taps = coop::recorder::make_taps(ctx.participant(), recorder);
      coop::dds::StepDriver driver(ctx, 10.0);
      for (const auto& tap : taps) {
        tap->drive_with(driver);
      }
      spdlog::info("recording {} topic(s) to {}", recorder.topics().size(), out_path);
      if (ctx.lockstep()) {
        spdlog::info("lockstep: waiting for coop_sim's writers before announcing");
        if (!coop::recorder::wait_for_discovery(taps, recorder.topics(), ctx.stop_flag())) {
          recorder.close();
          return 0;
        }
      }
      ctx.set_state(coop::AGENT_RUNNING);
      driver.run(
          [&](double) {
            recorder.tick(static_cast<std::uint64_t>(coop::runtime::wall_time_ns()));
            if (const std::string e = recorder.error(); !e.empty()) {
              throw std::runtime_error("recording to " + out_path + " failed: " + e);
            }
            ctx.set_detail(std::to_string(recorder.messages()) + " msgs, " +
                           std::to_string(recorder.bytes_written() >> 10) + " KiB");
          },
          false);
    }
    recorder.close();
    spdlog::info("closed {}: {} messages, {} bytes", out_path, recorder.messages(),
                 recorder.bytes_written());
    return 0;
  });
}
