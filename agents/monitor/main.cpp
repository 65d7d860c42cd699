// coop_monitor: prints, once per --period, what every agent on the bus reports on coop/status:
// rate, sequence gaps, one-way latency and liveliness. With --expect-agents it is also a check
// (exit 0 once that many agents each delivered --expect-samples samples, 1 on --timeout).
#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/runtime/clock.hpp"
#include "team_monitor.hpp"

namespace {
const char* state_text(coop::AgentState s) {
  switch (s) {
    case coop::AGENT_STARTING:
      return "starting";
    case coop::AGENT_RUNNING:
      return "running";
    case coop::AGENT_DEGRADED:
      return "degraded";
    case coop::AGENT_SAFE:
      return "safe";
    case coop::AGENT_STOPPING:
      return "stopping";
  }
  return "?";
}

std::string handle_key(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  std::string key;
  for (std::size_t i = 0; i < 16; ++i) {
    key.push_back(static_cast<char>(h.value[i]));
  }
  return key;
}
}  // namespace

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_monitor", "monitor",
                                "Prints what every agent reports on coop/status.");
  double period_s = 1.0;
  unsigned expect_agents = 0;
  unsigned expect_samples = 10;
  double timeout_s = 0.0;
  runner.options().add("period", "report period, s", &period_s);
  runner.options().add("expect-agents", "exit 0 once this many agents were heard (0 = never)",
                       &expect_agents);
  runner.options().add("expect-samples", "samples each expected agent must deliver",
                       &expect_samples);
  runner.options().add("timeout",
                       "exit 1 if the expectation is not met within this many s (0 = "
                       "no limit)",
                       &timeout_s);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    if (!(period_s >= 0.05 && period_s <= 3600.0)) {
      throw std::invalid_argument("--period must be in [0.05, 3600] s");
    }
    std::mutex mutex;
    coop::monitor::TeamMonitor monitor(ctx.name());
    std::map<std::string, std::string> writer_names;  // publication handle -> agent

    coop::dds::Reader<coop::AgentStatus> reader(
        ctx.participant(), coop::dds::topics::kAgentStatus,
        [&](const coop::AgentStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
          coop::monitor::StatusSample sample;
          sample.agent = s.agent().to_string();
          sample.role = s.role().to_string();
          sample.state = state_text(s.state());
          sample.detail = s.detail().to_string();
          sample.seq = s.header().seq();
          sample.sent_ns = s.header().wall_time_ns();
          sample.received_ns = coop::runtime::wall_time_ns();
          sample.overruns = s.loop_overruns();
          sample.catch_ups = s.loop_catch_ups();
          sample.rejected = s.rejected_inputs();
          sample.qos_mismatches = s.qos_mismatches();
          sample.stale = s.stale_events();
          std::lock_guard<std::mutex> lock(mutex);
          writer_names[handle_key(info.publication_handle)] = sample.agent;
          if (monitor.on_status(sample) && sample.agent != ctx.name()) {
            spdlog::info("new agent {} (role {}, pid {})", sample.agent, sample.role, s.pid());
          }
        });
    reader.on_liveliness([&](const coop::dds::LivelinessEvent& e) {
      if (e.alive) {
        return;
      }
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = writer_names.find(handle_key(e.writer));
      if (it != writer_names.end() && monitor.on_liveliness_lost(it->second)) {
        spdlog::warn("agent {} lost: liveliness lease expired", it->second);
      }
    });
    ctx.set_state(coop::AGENT_RUNNING);

    const auto start = std::chrono::steady_clock::now();
    int rc = 0;
    ctx.run_loop(1.0 / period_s, [&] {
      std::lock_guard<std::mutex> lock(mutex);
      for (const std::string& line : monitor.report(period_s)) {
        spdlog::info("{}", line);
      }
      if (expect_agents > 0 && monitor.agents_with_samples(expect_samples) >= expect_agents) {
        spdlog::info("expectation met: {} agent(s) delivered >= {} samples each", expect_agents,
                     expect_samples);
        ctx.stop_flag().request();
        return;
      }
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (timeout_s > 0.0 && elapsed > timeout_s) {
        spdlog::error("timeout after {:.1f} s: {} of {} expected agent(s) delivered >= {} samples",
                      elapsed, monitor.agents_with_samples(expect_samples), expect_agents,
                      expect_samples);
        rc = 1;
        ctx.stop_flag().request();
      }
    });
    return rc;
  });
}
