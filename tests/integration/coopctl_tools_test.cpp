// coopctl's tools against a running realtime team (label team): topic echo / hz, a live mission
// change that a restarted controller still gets from the team's mission store, bad missions
// refused before anything is sent, and the CSV export of the recording.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "support/process.hpp"

#ifndef COOP_SOURCE_DIR
#error "COOP_SOURCE_DIR must be defined"
#endif

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

std::string coopctl() { return bin("agents/coopctl/coopctl"); }

/// Runs a coopctl tool to completion; returns its exit code and stdout.
std::pair<int, std::string> run(std::vector<std::string> args, std::chrono::seconds timeout = 30s) {
  args.insert(args.begin(), coopctl());
  Process p(args);
  const auto rc = p.wait(timeout);
  return {rc.value_or(-1), p.stdout_text() + p.stderr_text()};
}

// scheduling { } that this user may not have: coopctl launch says so and starts nothing.
TEST(CoopctlTools, ALaunchThatCannotHaveItsRealtimePriorityStartsNothing) {
  if (geteuid() != 0 || !std::filesystem::exists("/usr/bin/setpriv")) {
    GTEST_SKIP() << "needs root and setpriv to run coopctl as an unprivileged user";
  }
  const std::string out = "/tmp/coop-rt-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  std::filesystem::permissions(out, std::filesystem::perms::all);
  Process launch(
      {"/usr/bin/setpriv", "--reuid", "65534", "--regid", "65534", "--clear-groups", coopctl(),
       "launch", std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/low_latency.txtpb",
       "--domain", std::to_string(unique_domain()), "--out", out + "/run", "--duration", "5"});
  ASSERT_EQ(launch.wait(30s).value_or(-1), 1) << launch.stdout_text() << launch.stderr_text();
  const std::string err = launch.stderr_text();
  EXPECT_NE(err.find("--rt-priority 20, which this user may not set here"), std::string::npos)
      << err;
  EXPECT_NE(err.find("CAP_SYS_NICE"), std::string::npos) << err;
  std::size_t logs = 0;
  for (const auto& f : std::filesystem::directory_iterator(out + "/run/logs")) {
    logs += f.path().extension() == ".log" ? 1 : 0;
  }
  EXPECT_EQ(logs, 0U) << "a process was started";
  std::filesystem::remove_all(out);
}

// scheduling { } CPUs this machine does not have: coopctl launch says so and starts nothing (the
// kernel would have started the process on the CPUs it has, and dropped the others unsaid).
TEST(CoopctlTools, ALaunchOnCpusThisMachineLacksStartsNothing) {
  const std::string out = "/tmp/coop-cpus-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  std::ofstream(out + "/scenario.txtpb")
      << read_file(std::string(COOP_SOURCE_DIR) +
                   "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb")
      << "\nscheduling { process: \"localizer\" cpus: \"0,1023\" }\n";
  Process launch({coopctl(), "launch", out + "/scenario.txtpb", "--domain",
                  std::to_string(unique_domain()), "--out", out + "/run", "--duration", "5"});
  ASSERT_EQ(launch.wait(30s).value_or(-1), 1) << launch.stdout_text() << launch.stderr_text();
  const std::string err = launch.stderr_text();
  EXPECT_NE(err.find("scheduling { } runs localizer at --cpus 0,1023, which this process may not "
                     "use here: CPU 1023 is not one this process may run on here"),
            std::string::npos)
      << err;
  std::size_t logs = 0;
  for (const auto& f : std::filesystem::directory_iterator(out + "/run/logs")) {
    logs += f.path().extension() == ".log" ? 1 : 0;
  }
  EXPECT_EQ(logs, 0U) << "a process was started";
  std::filesystem::remove_all(out);
}

/// Whether `stderr_text` holds the assertion inside Fast DDS 2.9 (Debian's build keeps them) that
/// once in a while aborts a process whose remote participant's lease timer fires after the
/// participant's proxy was cleared, seen as a team stops (coopctl README, "Known failure").
bool fastdds_pdp_assertion(const std::string& stderr_text) {
  return stderr_text.find("PDP::check_remote_participant_liveliness") != std::string::npos &&
         stderr_text.find("Assertion") != std::string::npos;
}

/// A build tree whose executables are the real ones, except the weighting broadcaster: its first
/// start exits with `first_exit` (what an agent does whose shared memory is stuck at start), and
/// the ones after run the real agent.
std::string bin_dir_whose_weighting_first_exits(const std::string& dir, int first_exit) {
  for (const char* exe : {"agents/recorder/coop_record", "agents/mission/coop_mission",
                          "agents/localizer/coop_localizer", "agents/controller/coop_controller",
                          "agents/uav/coop_uav", "agents/ugv/coop_ugv", "sim/app/coop_sim"}) {
    const std::filesystem::path link = std::filesystem::path(dir) / exe;
    std::filesystem::create_directories(link.parent_path());
    std::filesystem::create_symlink(bin(exe), link);
  }
  const std::string script = dir + "/agents/weighting/coop_weighting";
  std::filesystem::create_directories(dir + "/agents/weighting");
  std::ofstream(script) << "#!/bin/sh\nif [ ! -e " << dir << "/started ]; then touch " << dir
                        << "/started; echo 'stuck at start' >&2; exit " << first_exit
                        << "; fi\nexec " << bin("agents/weighting/coop_weighting") << " \"$@\"\n";
  std::filesystem::permissions(script, std::filesystem::perms::owner_all);
  return dir;
}

// An agent whose shared memory is stuck exits 75 so that a restart gets it a fresh port; in the
// team's first seconds too, coopctl restarts it instead of ending the run. Any other exit there
// is a start-up failure.
TEST(CoopctlTools, AnAgentStuckAtStartIsRestartedAndAnotherStartupFailureEndsTheRun) {
  const std::string out = "/tmp/coop-stuck-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  const auto launch_with = [&](int first_exit) {
    const std::string dir = out + "/exit" + std::to_string(first_exit);
    std::filesystem::remove_all(dir);  // a repeated run starts from a fresh bin dir
    return std::make_unique<Process>(std::vector<std::string>{
        coopctl(), "launch",
        std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb",
        "--domain", std::to_string(unique_domain()), "--out", dir + "/run", "--bin-dir",
        bin_dir_whose_weighting_first_exits(dir + "/bin", first_exit), "--duration", "3",
        "--time-mode", "realtime", "--restart-delay", "0.5"});
  };
  // One after the other: both on this process's domain.
  auto stuck = launch_with(75);
  int stuck_rc = stuck->wait(90s).value_or(-1);
  if (stuck_rc != 0 && fastdds_pdp_assertion(stuck->stderr_text())) {
    // Fast DDS 2.9's own assertion aborted coopctl as the team stopped (coopctl README, "Known
    // failure, not ours"): not what this test is about. Once more.
    std::fprintf(stderr, "coopctl aborted on Fast DDS's PDP assertion; running it again\n");
    stuck = launch_with(75);
    stuck_rc = stuck->wait(90s).value_or(-1);
  }
  ASSERT_EQ(stuck_rc, 0) << stuck->stdout_text() << stuck->stderr_text();
  const std::string restarted = stuck->stdout_text() + stuck->stderr_text();
  EXPECT_NE(restarted.find("weighting exited with 75 (stuck at start); restarted"),
            std::string::npos)
      << restarted;
  EXPECT_NE(restarted.find("simulator finished the scenario"), std::string::npos) << restarted;
  auto failed = launch_with(1);
  ASSERT_EQ(failed->wait(90s).value_or(-1), 1) << failed->stdout_text() << failed->stderr_text();
  const std::string ended = failed->stdout_text() + failed->stderr_text();
  EXPECT_NE(ended.find("weighting failed to start (exit 1): stuck at start"), std::string::npos)
      << ended;
  std::filesystem::remove_all(out);
}

TEST(CoopctlTools, EchoHzMissionAndExportAgainstALiveTeam) {
  const int domain = unique_domain();
  const std::string d = std::to_string(domain);
  const std::string out = "/tmp/coop-tools-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  // paper_sim1_scheme2 with a controller that coopctl restarts when it dies.
  std::string scenario = read_file(std::string(COOP_SOURCE_DIR) +
                                   "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb");
  const std::string spec = "ownership_strength: 10 }";
  ASSERT_NE(scenario.find(spec), std::string::npos);
  scenario.replace(scenario.find(spec), spec.size(), "ownership_strength: 10 restart: true }");
  std::ofstream(out + "/scenario.txtpb") << scenario;
  Process team({coopctl(), "launch", out + "/scenario.txtpb", "--domain", d, "--out", out,
                "--duration", "120", "--time-mode", "realtime", "--restart-delay", "0.5"});

  // echo: one altimeter sample, every field by name.
  auto [rc, text] = run({"topic", "echo", "coop/uav/altimeter", "--domain", d, "--count", "1"});
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("--- coop/uav/altimeter #"), std::string::npos) << text;
  EXPECT_NE(text.find("height_m: "), std::string::npos) << text;
  EXPECT_NE(text.find("header.sender: sim"), std::string::npos) << text;

  // echo --robot on a keyed topic: only that robot's rows.
  std::tie(rc, text) = run({"topic", "echo", "coop/ugv/velocity_cmd", "--domain", d, "--count", "3",
                            "--robot", "2", "--csv"});
  ASSERT_EQ(rc, 0) << text;
  {
    std::istringstream lines(text);
    std::string header;
    std::getline(lines, header);
    EXPECT_NE(header.find("robot_id"), std::string::npos) << header;
    int rows = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.empty()) continue;
      ++rows;
      EXPECT_NE(line.find(",controller,"), std::string::npos) << line;
      EXPECT_NE(line.find(",2,"), std::string::npos) << line;
    }
    EXPECT_EQ(rows, 3) << text;
  }

  // hz: the simulator's encoders, one instance per robot, at their nominal 100 Hz, no losses.
  std::tie(rc, text) =
      run({"topic", "hz", "coop/ugv/encoders", "--domain", d, "--duration", "3.2"});
  ASSERT_EQ(rc, 0) << text;
  for (int id = 1; id <= 4; ++id) {
    const std::regex robot("robot " + std::to_string(id) + " +([0-9.]+) Hz");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, robot)) << text;
    EXPECT_NEAR(std::stod(m[1]), 100.0, 25.0) << text;
  }
  EXPECT_NE(text.find("from sim"), std::string::npos) << text;

  // info: who writes and reads v_oa, as discovery reports them. The controller watches the
  // presence lease, the recorder and the weighting gain read without liveliness; all match.
  std::tie(rc, text) = run({"topic", "info", "coop/ugv/oa", "--domain", d, "--duration", "1.5"});
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("coop/ugv/oa (coop::ObstacleAvoidance): 4 writer(s), 3 reader(s)"),
            std::string::npos)
      << text;
  for (int id = 1; id <= 4; ++id) {
    EXPECT_TRUE(std::regex_search(
        text, std::regex("writer 'ugv_" + std::to_string(id) +
                         "' \\(pid [0-9]+ on host [^)]+\\): best effort, volatile, shared, "
                         "liveliness manual by topic 250 ms")))
        << text;
  }
  EXPECT_TRUE(std::regex_search(
      text, std::regex("reader 'controller' [^:]*: [^\\n]*liveliness manual by topic 250 ms")))
      << text;
  EXPECT_TRUE(
      std::regex_search(text, std::regex("reader 'recorder' [^:]*: [^\\n]*liveliness automatic")))
      << text;
  EXPECT_NE(text.find("0 mismatch(es)"), std::string::npos) << text;

  // A bad mission is refused before anything is sent.
  std::tie(rc, text) = run({"mission", "--domain", d, "--k-p", "-1"});
  EXPECT_EQ(rc, 2) << text;
  EXPECT_NE(text.find("nothing sent"), std::string::npos) << text;

  // A live change: Scheme 1, acknowledged by the controller through its task status.
  std::tie(rc, text) = run({"mission", "--domain", d, "--scheme", "1"});
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("sent mission revision 2"), std::string::npos) << text;
  EXPECT_NE(text.find("uses revision 2 (applied)"), std::string::npos) << text;

  // The controller killed -9 and restarted: it gets revision 2 from the mission store, not the
  // scenario's revision 1, although the coopctl that sent it has exited.
  const pid_t victim = find_agent("controller", domain);
  ASSERT_GT(victim, 0);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  // Asked until the restarted controller answers (restart delay 0.5 s, its start-up, and on a
  // loaded machine possibly a second of the shared-memory stall the kill can leave).
  const auto restarted_by = std::chrono::steady_clock::now() + 20s;
  do {
    std::this_thread::sleep_for(500ms);
    std::tie(rc, text) = run({"mission", "show", "--domain", d});
  } while (text.find("controller controller uses revision 2") == std::string::npos &&
           std::chrono::steady_clock::now() < restarted_by);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("current mission revision 2"), std::string::npos) << text;
  EXPECT_NE(text.find("controller controller uses revision 2"), std::string::npos) << text;
  std::tie(rc, text) =
      run({"topic", "echo", "coop/controller/status", "--domain", d, "--count", "1"});
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("scheme: SCHEME_1"), std::string::npos) << text;
  EXPECT_NE(text.find("mission_revision: 2"), std::string::npos) << text;

  team.signal(SIGINT);
  ASSERT_TRUE(team.wait(60s).has_value());

  // export: one CSV per recorded topic, named columns, the mission change visible in the data.
  std::tie(rc, text) = run({"export", out, "--csv", out + "/csv"});
  ASSERT_EQ(rc, 0) << text;
  const std::string status = read_file(out + "/csv/coop_controller_status.csv");
  ASSERT_FALSE(status.empty()) << text;
  const std::string header = status.substr(0, status.find('\n'));
  EXPECT_EQ(header.rfind("log_time_ns,header.sim_time_s,", 0), 0u) << header;
  EXPECT_NE(header.find(",mission_revision,"), std::string::npos) << header;
  EXPECT_TRUE(std::filesystem::exists(out + "/csv/coop_uav_altimeter.csv"));
  const std::string log = read_file(out + "/logs/mission.log");
  EXPECT_NE(log.find("mission revision 2 from coopctl_mission adopted"), std::string::npos) << log;
  // Bad input: a missing recording names the file.
  std::tie(rc, text) = run({"export", out + "/nothing.mcap", "--csv", out + "/csv2"});
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("nothing.mcap"), std::string::npos) << text;
}

TEST(CoopctlTools, ScheduledAndRequestedFaultsAreInjectedRecordedAndSurvived) {
  const int domain = unique_domain();
  const std::string d = std::to_string(domain);
  const std::string out = "/tmp/coop-faults-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  std::string scenario = read_file(std::string(COOP_SOURCE_DIR) +
                                   "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb");
  // A bad target fails the launch before anything starts, naming the fault.
  std::ofstream(out + "/bad.txtpb") << scenario << "faults { at_s: 1 target: \"gripper\" }\n";
  auto [rc, text] = run({"launch", out + "/bad.txtpb", "--domain", d, "--out", out + "/bad"});
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("faults[0]: no process 'gripper'"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(out + "/bad/recording.mcap"));

  std::ofstream(out + "/faults.txtpb")
      << scenario << "faults { at_s: 3 target: \"ugv:3\" signal: \"STOP\" restart_after_s: 1 }\n"
      << "faults { at_s: 6 target: \"localizer\" restart_after_s: 1 }\n";
  // 22 s: the last fault ends at 7 s. A kill -9 can leave a shared-memory port's mutex locked,
  // which stalls the writers into it (the simulator among them) for 3-5 s (README, "A kill -9
  // can stall the team's shared memory"); seen once in a dozen runs with 16 s, where the task had
  // not reconverged by the end (e_p 0.046). From the localizer's restart it takes about 2 s to
  // fall below 0.01 (0.06 at 8 s, 0.01 at 10 s, 4e-8 at 22 s in a run without a stall).
  Process team({coopctl(), "launch", out + "/faults.txtpb", "--domain", d, "--out", out + "/run",
                "--duration", "22", "--time-mode", "realtime"});
  std::this_thread::sleep_for(3s);
  std::tie(rc, text) = run({"kill", "ugv:2", "--domain", d, "--restart-after", "1"});
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("fault ugv_2"), std::string::npos) << text;
  EXPECT_NE(text.find("SIGKILL"), std::string::npos) << text;
  std::tie(rc, text) = run({"kill", "ugv", "--domain", d});
  EXPECT_EQ(rc, 1) << text;
  EXPECT_NE(text.find("refused: 'ugv' has 4 processes"), std::string::npos) << text;
  const auto done = team.wait(120s);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(*done, 0) << team.stdout_text() << team.stderr_text();

  // Every fault, exit and restart is in the recording's coop/events channel.
  std::tie(rc, text) =
      run({"export", out + "/run", "--csv", out + "/csv", "--topics", "coop/events"});
  ASSERT_EQ(rc, 0) << text;
  const std::string events = read_file(out + "/csv/coop_events.csv");
  for (const char* line : {",fault,ugv_3,\"SIGSTOP", ",fault,ugv_3,SIGCONT", ",fault,localizer,",
                           ",exit,localizer,\"exit code 137", ",restart,localizer,",
                           ",fault,ugv_2,\"SIGKILL", ",restart,ugv_2,", ",note,ugv,"}) {
    EXPECT_NE(events.find(line), std::string::npos) << line << "\n" << events;
  }
  // The team came back: four UGVs again, no safe command, the task converged.
  const std::string summary = read_file(out + "/run/report/summary.json");
  const std::regex final_ep("\"ep_norm_final\": ([0-9.e-]+)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, final_ep)) << summary;
  EXPECT_LT(std::stod(m[1]), 0.01) << summary;
}

// Realtime; the lockstep variant follows.
TEST(CoopctlTools, ASeededFaultCampaignIsDetectedAndRecoveredWithNothingLost) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-campaign-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  auto [rc, text] =
      run({"faults",
           std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb",
           "--events", "5", "--seed", "3", "--spacing", "6", "--time-mode", "realtime", "--domain",
           std::to_string(domain), "--out", out, "--json", out + "/campaign.json"},
          240s);
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("fault campaign: 5 event(s), seed 3"), std::string::npos) << text;
  const std::string json = read_file(out + "/campaign.json");
  for (const char* want :
       {"\"faults\": 5", "\"detected\": 5", "\"recovered\": 5", "\"collisions\": 0",
        "\"lost_records\": 0", "\"recording_finished\": true"}) {
    EXPECT_NE(json.find(want), std::string::npos) << want << "\n" << json;
  }
  // The campaign is the seed's: the scenario written into the run folder lists it.
  EXPECT_NE(read_file(out + "/scenario.txtpb").find("seed: 3"), std::string::npos);
}

// Lockstep: a killed agent stalls the simulator for the lockstep timeout and no sim time passes,
// so a restart within that stall comes back before the controller (which judges staleness in
// sim time) could drop it. The simulator, which waits for it, reports the drop or the new
// process on coop/events (kind "lockstep"), and the campaign counts that as the detection.
TEST(CoopctlTools, ALockstepFaultCampaignIsDetectedThroughTheSimulator) {
  const int domain = unique_domain();
  const std::string out = "/tmp/coop-campaign-lockstep-" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  auto [rc, text] =
      run({"faults",
           std::string(COOP_SOURCE_DIR) + "/launch_scripts/scenarios/paper_sim1_scheme2.txtpb",
           "--events", "3", "--seed", "6", "--spacing", "4", "--targets",
           "ugv_2,localizer,controller", "--time-mode", "lockstep", "--domain",
           std::to_string(domain), "--out", out, "--json", out + "/campaign.json"},
          240s);
  EXPECT_EQ(rc, 0) << text;
  const std::string json = read_file(out + "/campaign.json");
  for (const char* want :
       {"\"faults\": 3", "\"detected\": 3", "\"recovered\": 3", "\"collisions\": 0",
        "\"lost_records\": 0", "lockstep: or the simulator drops or replaces it",
        // seed 6 kills each target once: a restarted localizer is handed its inputs'
        // transient-local history, which it must not take as current (Reader's history cutoff)
        "\"target\": \"controller\"", "\"target\": \"ugv_2\"", "\"target\": \"localizer\""}) {
    EXPECT_NE(json.find(want), std::string::npos) << want << "\n" << json;
  }
  EXPECT_NE(read_file(out + "/logs/sim.log").find("replaced: a new process acknowledges"),
            std::string::npos);
}

}  // namespace
}  // namespace coop::testing
