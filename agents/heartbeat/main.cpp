// coop_heartbeat: the smallest coop agent. Publishes its status on coop/status at --rate Hz,
// each sample numbered, so a monitor can measure rate, loss and latency.
#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_heartbeat", "heartbeat",
                                "Publishes a numbered beat on coop/status at a fixed rate.");
  double rate_hz = 10.0;
  unsigned count = 0;
  runner.options().add("rate", "beats per second", &rate_hz);
  runner.options().add("count", "stop after this many beats (0 = run until stopped)", &count);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) {
      throw std::invalid_argument("--rate must be in (0, 1000] Hz");
    }
    ctx.set_state(coop::AGENT_RUNNING);
    unsigned beats = 0;
    ctx.run_loop(rate_hz, [&] {
      ++beats;
      ctx.set_detail("beat " + std::to_string(beats));
      ctx.publish_status();
      if (count != 0 && beats >= count) {
        spdlog::info("{} beats sent", beats);
        ctx.stop_flag().request();
      }
    });
    return 0;
  });
}
