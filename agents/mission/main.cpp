// coop_mission: publishes the mission (coop/mission, reliable + transient local: late joiners
// get it) from a scenario file, with command-line overrides, and keeps it available until
// stopped (or for --hold seconds). It is also the team's mission store: a newer revision from
// `coopctl mission` is adopted and kept available for late joiners.
#include <cmath>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "coop/dds/agent.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/scenario/scenario.hpp"
#include "mission_io.hpp"

int main(int argc, char** argv) {
  coop::dds::AgentRunner runner("coop_mission", "mission", "Publishes the mission settings.");
  std::string scenario_path;
  std::string scheme;
  double gamma_star = NAN;
  double radius = NAN;
  double nav_x = NAN;
  double nav_y = NAN;
  double k_oa = NAN;
  double hold_s = 0.0;
  unsigned revision = 1;
  runner.options().add("scenario", "scenario file with the mission (else defaults)",
                       &scenario_path);
  runner.options().add("scheme", "override: 1 | 2 | 2a", &scheme);
  runner.options().add("gamma-star", "override: desired image variance", &gamma_star);
  runner.options().add("formation-radius", "override: formation radius R, m", &radius);
  runner.options().add("nav-x", "override: navigation velocity x, m/s", &nav_x);
  runner.options().add("nav-y", "override: navigation velocity y, m/s", &nav_y);
  runner.options().add("k-oa", "override: adaptive slope, s/m", &k_oa);
  runner.options().add("revision", "mission revision number", &revision);
  runner.options().add("hold", "exit after this many s (0 = keep serving until stopped)", &hold_s);
  return runner.run(argc, argv, [&](coop::dds::AgentContext& ctx) {
    coop::control::Mission m;
    if (!scenario_path.empty()) {
      const auto s = coop::scenario::load_scenario_file(scenario_path);
      m = coop::controller::mission_from_scenario(s.mission());
    }
    if (!scheme.empty()) {
      const auto parsed = coop::controller::parse_scheme(scheme);
      if (!parsed) {
        throw std::invalid_argument("--scheme must be 1, 2 or 2a");
      }
      m.scheme = *parsed;
    }
    if (!std::isnan(gamma_star)) m.gamma_star = gamma_star;
    if (!std::isnan(radius)) m.formation_radius_m = radius;
    if (!std::isnan(nav_x)) m.v_nav_m_s.x() = nav_x;
    if (!std::isnan(nav_y)) m.v_nav_m_s.y() = nav_y;
    if (!std::isnan(k_oa)) m.k_oa_s_m = k_oa;
    if (const auto err = coop::control::check_mission(m)) {
      throw std::invalid_argument(std::string("mission ") + err->parameter + " " +
                                  err->requirement);
    }
    coop::dds::Writer<coop::MissionSettings> writer(ctx.participant(), coop::dds::topics::kMission);
    coop::MissionSettings msg;
    coop::controller::mission_to_idl(m, msg);
    msg.revision(revision);
    writer.write(msg);
    spdlog::info(
        "mission revision {} published: {}, gamma* {}, R {} m, v_nav ({}, {}) m/s, k_oa {}",
        revision, coop::controller::scheme_name(m.scheme), m.gamma_star, m.formation_radius_m,
        m.v_nav_m_s.x(), m.v_nav_m_s.y(), m.k_oa_s_m);
    // The team's mission store: a newer revision published by someone else (coopctl mission)
    // is adopted and re-published here, so it outlives that short-lived publisher and a
    // late-joining or restarted agent still gets it (transient local).
    std::mutex mutex;
    coop::controller::RevisionGate revisions;
    revisions.newer(revision);
    coop::dds::Reader<coop::MissionSettings> others(
        ctx.participant(), coop::dds::topics::kMission,
        [&](const coop::MissionSettings& in, const eprosima::fastdds::dds::SampleInfo&) {
          if (in.header().sender().to_string() == ctx.name()) {
            return;
          }
          std::lock_guard<std::mutex> lock(mutex);
          if (!revisions.newer(in.revision())) {
            return;
          }
          if (const auto err =
                  coop::control::check_mission(coop::controller::mission_from_idl(in))) {
            ctx.count_rejected();
            spdlog::warn("mission revision {} from {} not adopted: {} {}", in.revision(),
                         in.header().sender().to_string(), err->parameter, err->requirement);
            return;
          }
          const std::string from = in.header().sender().to_string();
          const auto adopted = in.revision();
          msg = in;
          writer.write(msg);  // may deliver to `others` in this thread: `in` is not used after
          spdlog::info("mission revision {} from {} adopted and kept for late joiners", adopted,
                       from);
        });
    ctx.set_state(coop::AGENT_RUNNING);
    if (hold_s > 0.0) {
      ctx.stop_flag().wait_until(std::chrono::steady_clock::now() +
                                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(hold_s)));
    } else {
      ctx.stop_flag().wait();
    }
    return 0;
  });
}
