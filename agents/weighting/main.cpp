// coop_weighting: the weighting-gain broadcaster. Reads every coop/ugv/oa, broadcasts
// w_G = 1 + k_oa max_i |v_oa,i| on coop/weighting/gain at --rate. k_oa follows the mission.
#include <mutex>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "mission_io.hpp"
#include "weighting_gain.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_weighting", "weighting",
                                "Broadcasts w_G = 1 + k_oa max_i |v_oa,i|.");
  double k_oa = 200.0;
  double rate_hz = 100.0;
  double stale_s = 0.5;
  runner.options().add("k-oa", "slope k_oa, s/m, until a mission says otherwise", &k_oa);
  runner.options().add("rate", "broadcast rate, Hz", &rate_hz);
  runner.options().add("stale-after", "a v_oa older than this is left out, s", &stale_s);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    coop::weighting::WeightingGainBroadcaster core(k_oa, stale_s);
    std::mutex mutex;
    auto& p = ctx.participant();
    coop::dds::Writer<coop::WeightingGain> out(p, coop::dds::topics::kWeightingGain);
    coop::dds::Reader<coop::ObstacleAvoidance> oa(
        p, coop::dds::topics::kObstacleAvoidance,
        [&](const coop::ObstacleAvoidance& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!core.on_oa(m.robot_id(), m.header().sim_time_s(),
                          {m.v_oa_m_s().x(), m.v_oa_m_s().y()})) {
            ctx.count_rejected();
          }
        });
    coop::controller::RevisionGate revisions;
    coop::dds::Reader<coop::MissionSettings> mission(
        p, coop::dds::topics::kMission,
        [&](const coop::MissionSettings& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!revisions.newer(m.revision())) {
            return;  // an older revision (another writer's, received late)
          }
          if (core.set_k_oa(m.k_oa_s_m())) {
            spdlog::info("k_oa = {} s/m from mission revision {}", m.k_oa_s_m(), m.revision());
          } else {
            ctx.count_rejected();
            spdlog::warn("mission revision {}: k_oa {} rejected", m.revision(), m.k_oa_s_m());
          }
        });
    coop::dds::StepDriver driver(ctx, rate_hz);
    driver.input(oa);
    driver.input(mission);
    driver.output(out);
    ctx.set_state(coop::AGENT_RUNNING);
    coop::WeightingGain msg;
    driver.run([&](double now_s) {
      coop::weighting::GainResult g;
      {
        std::lock_guard<std::mutex> lock(mutex);
        g = core.gain(now_s);
        msg.k_oa_s_m(core.k_oa_s_m());
      }
      msg.header().sim_time_s(now_s);
      msg.w_g(g.w_g);
      msg.max_v_oa_m_s(g.max_v_oa_m_s);
      msg.contributors(g.contributors);
      out.write(msg);
    });
    return 0;
  });
}
