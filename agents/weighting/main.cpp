// coop_weighting: the weighting-gain broadcaster. Reads every coop/ugv/oa, broadcasts
// w_G = 1 + k_oa max_i |v_oa,i| on coop/weighting/gain at --rate. k_oa follows the mission.
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "controller_core.hpp"
#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/step_driver.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/options.hpp"
#include "mission_io.hpp"
#include "weighting_gain.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_weighting", "weighting",
                                "Broadcasts w_G = 1 + k_oa max_i |v_oa,i|.");
  double k_oa = 200.0;
  double rate_hz = 100.0;
  double stale_s = 0.5;
  std::string ugv_ids;
  runner.options().add("k-oa", "slope k_oa, s/m, until a mission says otherwise", &k_oa);
  runner.options().add("rate", "broadcast rate, Hz", &rate_hz);
  runner.options().add("stale-after", "a v_oa older than this is left out, s", &stale_s);
  runner.options().add("ugv-ids",
                       "comma-separated robot ids of the team; a v_oa of any other id is "
                       "refused (default: every id is taken)",
                       &ugv_ids);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    coop::weighting::WeightingGainBroadcaster core(
        k_oa, stale_s, coop::runtime::parse_id_list(ugv_ids, "--ugv-ids"));
    core.set_only_earlier_terms(ctx.lockstep());  // deterministic lockstep (see the header)
    std::mutex mutex;
    std::set<std::uint32_t> warned_ids;
    auto& p = ctx.participant();
    coop::dds::Writer<coop::WeightingGain> out(p, coop::dds::topics::kWeightingGain);
    // The gain needs the v_oa values only (stale ones age out by --stale-after): its reader watches
    // no liveliness, which would cost an event-thread wake per sample (reader.hpp).
    coop::dds::ReaderOptions oa_options;
    oa_options.watch_liveliness = false;
    coop::dds::Reader<coop::ObstacleAvoidance> oa(
        p, coop::dds::topics::kObstacleAvoidance,
        [&](const coop::ObstacleAvoidance& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!core.on_oa(m.robot_id(), m.header().sim_time_s(),
                          {m.v_oa_m_s().x(), m.v_oa_m_s().y()})) {
            ctx.count_rejected();
            if (core.unknown_ids().count(m.robot_id()) != 0 &&
                warned_ids.insert(m.robot_id()).second) {
              spdlog::warn("ignoring v_oa of robot id {}: not in the team ({})", m.robot_id(),
                           ugv_ids);
            }
          }
        },
        oa_options);
    // The whole mission is checked (as the controller does), not only k_oa: a mission the
    // controller refuses must not change the gain either.
    coop::controller::RevisionGate revisions;
    coop::dds::Reader<coop::MissionSettings> mission(
        p, coop::dds::topics::kMission,
        [&](const coop::MissionSettings& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!revisions.is_newer(m.revision())) {
            return;  // an older revision (another writer's, received late)
          }
          const auto why =
              coop::controller::check_mission_plausible(coop::controller::mission_from_idl(m));
          if (!why && core.set_k_oa(m.k_oa_s_m())) {
            revisions.accept(m.revision());
            spdlog::info("k_oa = {} s/m from mission revision {}", m.k_oa_s_m(), m.revision());
          } else {
            ctx.count_rejected();
            spdlog::warn("mission revision {} rejected: {}; keeping k_oa {} s/m", m.revision(),
                         why ? *why : "k_oa out of range", core.k_oa_s_m());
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
