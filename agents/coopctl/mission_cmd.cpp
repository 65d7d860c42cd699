#include "mission_cmd.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

#include "coop/dds/participant.hpp"
#include "coop/dds/reader.hpp"
#include "coop/dds/writer.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/stop.hpp"
#include "mission_io.hpp"

namespace coop::coopctl {

namespace {

void print_mission(const char* what, std::uint32_t revision, const std::string& from,
                   const control::Mission& m) {
  std::printf(
      "%s revision %u (from %s): %s, sigma* (%g, %g), gamma* %g, formation %s R %g m, "
      "v_nav (%g, %g) m/s, K_p (%g, %g, %g) 1/s, k_s %g 1/s, w_A (%g, %g, %g), w_G %g, "
      "k_oa %g s/m\n",
      what, revision, from.c_str(), controller::scheme_name(m.scheme), m.sigma_star.x(),
      m.sigma_star.y(), m.gamma_star, m.formation_enabled ? "on" : "off", m.formation_radius_m,
      m.v_nav_m_s.x(), m.v_nav_m_s.y(), m.k_p_1_s.x(), m.k_p_1_s.y(), m.k_p_1_s.z(), m.k_s_1_s,
      m.w_A.x(), m.w_A.y(), m.w_A.z(), m.w_G, m.k_oa_s_m);
}

}  // namespace

int mission_command(int argc, char** argv) {
  int domain = 0;
  std::string profile;
  std::string scheme;
  std::string formation;
  double gamma_star = NAN;
  double radius = NAN;
  double nav_x = NAN;
  double nav_y = NAN;
  double k_oa = NAN;
  double k_s = NAN;
  double k_p = NAN;
  double w_g = NAN;
  double wait_s = 5.0;
  runtime::OptionParser parser("coopctl mission [show] [changes]");
  parser.add("domain", "DDS domain of the team", &domain);
  parser.add("profile", "participant profile", &profile);
  parser.add("scheme", "1 | 2 | 2a", &scheme);
  parser.add("gamma-star", "desired image variance", &gamma_star);
  parser.add("formation", "on | off", &formation);
  parser.add("formation-radius", "formation radius R, m", &radius);
  parser.add("nav-x", "navigation velocity x, m/s", &nav_x);
  parser.add("nav-y", "navigation velocity y, m/s", &nav_y);
  parser.add("k-oa", "adaptive slope of Scheme 2a, s/m", &k_oa);
  parser.add("k-s", "formation gain, 1/s", &k_s);
  parser.add("k-p", "primary-task gain (all three axes), 1/s", &k_p);
  parser.add("w-g", "fixed UGV weight of Scheme 2", &w_g);
  parser.add("wait", "how long to wait for the team, s", &wait_s);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl mission")) {
    return *rc;
  }
  const bool show = !parser.positional().empty() && parser.positional()[0] == "show";
  if (!parser.positional().empty() && !show) {
    std::fprintf(stderr, "coopctl mission: unexpected '%s' (only 'show' or --changes)\n",
                 parser.positional()[0].c_str());
    return 2;
  }
  if (!(wait_s > 0.0)) {
    std::fprintf(stderr, "coopctl mission: --wait must be > 0\n");
    return 2;
  }
  dds::route_fastdds_log_to_spdlog();
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  try {
    dds::Participant participant(dds::ParticipantOptions{domain, profile, "", "coopctl_mission"});
    std::mutex mutex;
    std::optional<MissionSettings> current;
    std::map<std::string, std::uint32_t> applied;  // controller -> mission revision in use
    std::uint32_t adopted = 0;                     // highest revision re-published by others
    std::uint32_t proposed = 0;
    dds::Reader<MissionSettings> missions(
        participant, dds::topics::kMission,
        [&](const MissionSettings& m, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!current || m.revision() > current->revision()) {
            current = m;
          }
          if (proposed != 0 && m.revision() == proposed &&
              m.header().sender().to_string() != participant.name()) {
            adopted = proposed;
          }
        });
    dds::Reader<TaskStatus> status(
        participant, dds::topics::kTaskStatus,
        [&](const TaskStatus& t, const eprosima::fastdds::dds::SampleInfo&) {
          std::lock_guard<std::mutex> lock(mutex);
          applied[t.controller().to_string()] = t.mission_revision();
        });
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(wait_s));
    const auto wait_for = [&](auto pred) {
      while (!stop.requested() && std::chrono::steady_clock::now() < deadline) {
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (pred()) {
            return true;
          }
        }
        stop.wait_until(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
      }
      std::lock_guard<std::mutex> lock(mutex);
      return pred();
    };
    // Transient local: the current mission arrives on match; give late samples a moment too.
    if (!wait_for([&] { return current.has_value() && !applied.empty(); }) && !current) {
      std::fprintf(stderr,
                   "coopctl mission: no mission on domain %d within %.1f s (is a team "
                   "running?)\n",
                   domain, wait_s);
      return 1;
    }
    MissionSettings now_msg;
    std::map<std::string, std::uint32_t> in_use;
    {
      std::lock_guard<std::mutex> lock(mutex);
      now_msg = *current;
      in_use = applied;
    }
    control::Mission m = controller::mission_from_idl(now_msg);
    print_mission("current mission", now_msg.revision(), now_msg.header().sender().to_string(), m);
    for (const auto& [name, rev] : in_use) {
      std::printf("  controller %s uses revision %u\n", name.c_str(), rev);
    }
    if (show) {
      return 0;
    }
    bool changed = false;
    if (!scheme.empty()) {
      const auto parsed = controller::parse_scheme(scheme);
      if (!parsed) {
        std::fprintf(stderr, "coopctl mission: --scheme must be 1, 2 or 2a\n");
        return 2;
      }
      m.scheme = *parsed;
      changed = true;
    }
    if (!formation.empty()) {
      if (formation != "on" && formation != "off") {
        std::fprintf(stderr, "coopctl mission: --formation must be on or off\n");
        return 2;
      }
      m.formation_enabled = formation == "on";
      changed = true;
    }
    const auto set = [&](double v, double& field) {
      if (!std::isnan(v)) {
        field = v;
        changed = true;
      }
    };
    set(gamma_star, m.gamma_star);
    set(radius, m.formation_radius_m);
    set(nav_x, m.v_nav_m_s.x());
    set(nav_y, m.v_nav_m_s.y());
    set(k_oa, m.k_oa_s_m);
    set(k_s, m.k_s_1_s);
    set(w_g, m.w_G);
    if (!std::isnan(k_p)) {
      m.k_p_1_s = Eigen::Vector3d::Constant(k_p);
      changed = true;
    }
    if (!changed) {
      std::fprintf(stderr, "coopctl mission: nothing to change (see --help); 'show' prints it\n");
      return 2;
    }
    if (const auto err = control::check_mission(m)) {
      std::fprintf(stderr, "coopctl mission: %s %s (got %g); nothing sent\n", err->parameter,
                   err->requirement, err->value);
      return 2;
    }
    MissionSettings msg;
    controller::mission_to_idl(m, msg);
    msg.revision(now_msg.revision() + 1);
    {
      std::lock_guard<std::mutex> lock(mutex);
      proposed = msg.revision();
    }
    dds::Writer<MissionSettings> writer(participant, dds::topics::kMission);
    writer.write(msg);
    print_mission("sent mission", msg.revision(), participant.name(), m);
    // Done when a controller runs it (its task status says so) and the team's mission store
    // re-publishes it for late joiners; the writer stays alive until then.
    const bool acknowledged = wait_for([&] {
      for (const auto& [name, rev] : applied) {
        if (rev == proposed) {
          return true;
        }
      }
      return false;
    });
    const bool stored = wait_for([&] { return adopted == proposed; });
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [name, rev] : applied) {
      std::printf("  controller %s uses revision %u%s\n", name.c_str(), rev,
                  rev == proposed ? " (applied)" : "");
    }
    if (!stored) {
      std::printf("  note: no mission store re-published it; a restarted agent gets revision %u\n",
                  now_msg.revision());
    }
    if (!acknowledged) {
      std::fprintf(stderr, "coopctl mission: no controller applied revision %u within %.1f s\n",
                   proposed, wait_s);
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl mission: %s\n", e.what());
    return 1;
  }
}

}  // namespace coop::coopctl
