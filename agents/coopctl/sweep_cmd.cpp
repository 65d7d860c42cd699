#include "sweep_cmd.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <google/protobuf/text_format.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "coop/dds/participant.hpp"
#include "coop/runtime/logging.hpp"
#include "coop/runtime/options.hpp"
#include "coop/runtime/qos_settings.hpp"
#include "coop/runtime/stop.hpp"
#include "coop/scenario/scenario.hpp"
#include "latency.hpp"
#include "report.hpp"
#include "supervisor.hpp"
#include "sweep.hpp"
#include "team_plan.hpp"

namespace coop::coopctl {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

/// Starts argv with stdout and stderr into `log`, in its own process group (Ctrl-C reaches the
/// sweep, which stops the child in order), SIGTERM when the sweep dies.
pid_t spawn(const std::vector<std::string>& argv, const std::string& log) {
  SpawnOptions o;
  o.own_process_group = true;
  o.clear_signal_mask = true;
  return spawn_child(argv, log, o);
}

/// The exit code of a finished child (128 + signal if killed), nullopt while it runs.
std::optional<int> reap(pid_t pid) {
  int status = 0;
  const pid_t r = waitpid(pid, &status, WNOHANG);
  if (r == pid) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  if (r < 0) return -1;
  return std::nullopt;
}

int stop_child(pid_t pid) {
  kill(pid, SIGTERM);
  for (int i = 0; i < 150; ++i) {  // coopctl launch stops its team and writes the report
    if (auto rc = reap(pid)) return *rc;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  return 128 + SIGKILL;
}

/// A participant that only listens to discovery: the QoS every coop writer of the team announces
/// (reliability, deadline, liveliness lease), as its readers see it. It creates no endpoint, so it
/// cannot disturb the team or provoke a QoS mismatch.
class QosProbe : public fdds::DomainParticipantListener {
 public:
  QosProbe(int domain, const std::string& profile) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    const std::string file = dds::default_profiles_file();
    if (factory->load_XML_profiles_file(file) != dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError("profiles file '" + file + "' could not be loaded");
    }
    fdds::DomainParticipantQos qos;
    const std::string name = profile.empty() ? dds::default_profile() : profile;
    if (factory->get_participant_qos_from_profile(name, qos) != dds::ReturnCode_t::RETCODE_OK) {
      throw dds::DdsError("participant profile '" + name + "' not found in '" + file + "'");
    }
    qos.name("coopctl_sweep_probe");
    // Ports no coop process of the team will claim (they skip the ids others hold).
    qos.wire_protocol().participant_id = dds::claim_participant_id(domain, "/dev/shm", &id_fd_);
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos, this,
                                               fdds::StatusMask::none());
    if (participant_ == nullptr) {
      dds::release_participant_id(id_fd_);
      throw dds::DdsError("cannot create the QoS probe's participant on domain " +
                          std::to_string(domain));
    }
  }
  ~QosProbe() override {
    participant_->set_listener(nullptr);
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    dds::release_participant_id(id_fd_);
  }
  QosProbe(const QosProbe&) = delete;
  QosProbe& operator=(const QosProbe&) = delete;

  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    const std::string topic = info.info.topicName().to_string();
    if (topic.rfind("coop/", 0) != 0) return;
    const auto& q = info.info.m_qos;
    const auto ms = [](const eprosima::fastrtps::Duration_t& d) {
      return d == eprosima::fastrtps::c_TimeInfinite ? 0.0 : static_cast<double>(d.to_ns()) / 1e6;
    };
    std::lock_guard<std::mutex> lock(mutex_);
    ++f_.writers;
    last_writer_at_ = std::chrono::steady_clock::now();
    if (topic == "coop/uav/camera") {
      f_.camera_reliability =
          q.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best_effort";
    }
    if (topic == "coop/ugv/velocity_cmd") {
      f_.ugv_cmd_deadline_ms = ms(q.m_deadline.period);
    }
    if (topic == "coop/ugv/oa") {  // presence: the liveliness that detects a lost UGV
      f_.ugv_oa_lease_ms = ms(q.m_liveliness.lease_duration);
    }
  }

  sweep::ProbeFigures figures() const {
    std::lock_guard<std::mutex> lock(mutex_);
    sweep::ProbeFigures f = f_;
    f.ran = true;
    return f;
  }
  /// The three QoS are known and no new writer came for 1.5 s: the team's writers are all
  /// discovered (the count then is the team's, not however many a loaded start had announced
  /// when the last of the three arrived).
  bool complete() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return !f_.camera_reliability.empty() && f_.ugv_cmd_deadline_ms >= 0.0 &&
           f_.ugv_oa_lease_ms >= 0.0 &&
           std::chrono::steady_clock::now() - last_writer_at_ > std::chrono::milliseconds(1500);
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  int id_fd_ = -1;
  mutable std::mutex mutex_;
  sweep::ProbeFigures f_;
  std::chrono::steady_clock::time_point last_writer_at_;
};

struct SweepOptions {
  std::string grid;
  double duration_s = 10.0;
  std::string out;
  std::string time_mode = "realtime";
  int domain = 0;
  std::string bin_dir;
  std::string log_level = "info";
  bool probe = true;
};

bool write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  f.close();
  if (!f) {
    spdlog::error("coopctl sweep: cannot write {}", path.string());
    return false;
  }
  return true;
}

/// One cell: its scenario file, the launch, the probe meanwhile, then its figures.
sweep::CellResult run_cell(const scenario::Scenario& base, const sweep::Cell& cell,
                           const SweepOptions& o, const fs::path& dir, runtime::StopFlag& stop) {
  sweep::CellResult r;
  r.cell = cell;
  const fs::path cell_dir = dir / cell.name;
  std::error_code ec;
  fs::create_directories(cell_dir, ec);
  const std::string scenario_path = (cell_dir / "scenario.txtpb").string();
  scenario::Scenario s;
  try {
    s = sweep::cell_scenario(base, cell, scenario_path);
    std::string text;
    google::protobuf::TextFormat::PrintToString(s, &text);
    if (!write_text(scenario_path, "# coopctl sweep cell " + cell.name + "\n" + text)) {
      r.status = "cannot write the scenario";
      return r;
    }
  } catch (const std::exception& e) {
    r.status = e.what();
    return r;
  }
  const fs::path run_dir = cell_dir / "run";
  fs::remove_all(run_dir, ec);
  std::vector<std::string> argv = {self_executable(),
                                   "launch",
                                   scenario_path,
                                   "--out",
                                   run_dir.string(),
                                   "--duration",
                                   std::to_string(o.duration_s),
                                   "--time-mode",
                                   o.time_mode,
                                   "--domain",
                                   std::to_string(o.domain),
                                   "--log-level",
                                   o.log_level};
  if (!o.bin_dir.empty()) argv.insert(argv.end(), {"--bin-dir", o.bin_dir});
  const auto t0 = Clock::now();
  pid_t pid = -1;
  try {
    pid = spawn(argv, (cell_dir / "launch.log").string());
  } catch (const std::exception& e) {
    r.status = std::string("cannot start coopctl launch: ") + e.what();
    return r;
  }
  std::unique_ptr<QosProbe> probe;
  if (o.probe) {
    try {
      LaunchOptions lo;
      probe = std::make_unique<QosProbe>(o.domain, team_profile(s, lo));
    } catch (const std::exception& e) {
      spdlog::warn("cell {}: no QoS probe: {}", cell.name, e.what());
    }
  }
  // Lockstep runs take longer than their sim time; generous, but a hung launch still ends.
  const double limit_s = 60.0 + o.duration_s * (o.time_mode == "lockstep" ? 10.0 : 3.0);
  std::optional<int> rc;
  while (!(rc = reap(pid))) {
    if (stop.requested()) {
      rc = stop_child(pid);
      r.status = "stopped (Ctrl-C)";
      break;
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() > limit_s) {
      rc = stop_child(pid);
      r.status = "timed out after " + std::to_string(static_cast<int>(limit_s)) + " s";
      break;
    }
    if (probe != nullptr && probe->complete()) {
      r.probe = probe->figures();
      probe.reset();  // seen what it needed: leave the team alone
    }
    stop.wait_until(Clock::now() + std::chrono::milliseconds(100));
  }
  if (probe != nullptr) {
    r.probe = probe->figures();
    probe.reset();
  }
  r.exit_code = *rc;
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (r.status == "not run") {
    r.status = r.exit_code == 0 ? "ok" : "launch exit " + std::to_string(r.exit_code);
  }
  const fs::path mcap = run_dir / "recording.mcap";
  if (!fs::exists(mcap)) {
    if (r.status == "ok") r.status = "no recording";
    return r;
  }
  try {
    const latency::Report report = latency_from_mcap(mcap.string(), scenario::qos_settings(s));
    write_text(cell_dir / "latency.json", latency::to_json(report));
    sweep::fill_latency(report, r);
    const RunSeries run = load_run(mcap.string());
    r.summary = summarize(run);
  } catch (const std::exception& e) {
    spdlog::error("cell {}: cannot read {}: {}", cell.name, mcap.string(), e.what());
    if (r.status == "ok") r.status = std::string("unreadable recording: ") + e.what();
  }
  return r;
}

}  // namespace

int sweep_command(int argc, char** argv) {
  runtime::setup_logging("coopctl", spdlog::level::info);
  SweepOptions o;
  bool no_probe = false;
  runtime::OptionParser parser(
      "coopctl sweep SCENARIO --grid SPEC",
      "Runs the scenario once per cell of a grid of settings (QoS, team size, rates, any scalar "
      "scenario field) and writes sweep.csv, a table and plots of latency and task error.");
  parser.add("grid",
             "the grid: KEY=V1,V2;KEY2=... with KEY = ugvs (team size) or a scenario field "
             "(qos.reliability, qos.depth, qos.transport, rates.camera_hz, ...)",
             &o.grid);
  parser.add("duration", "sim seconds per cell", &o.duration_s);
  parser.add("out", "sweep folder (default runs/<scenario>-sweep-<time>)", &o.out);
  parser.add("time-mode", "realtime (default) | lockstep", &o.time_mode);
  parser.add("domain", "DDS domain of every cell", &o.domain);
  parser.add("bin-dir", "build tree with the executables (default: coopctl's)", &o.bin_dir);
  parser.add("log-level", "agents' log level", &o.log_level);
  parser.add_flag("no-probe", "do not probe the QoS the team's writers announce", &no_probe);
  if (const auto rc = parser.parse_or_exit(argc, argv, "coopctl sweep")) {
    return *rc;
  }
  o.probe = !no_probe;
  if (parser.positional().size() != 1 || o.grid.empty()) {
    std::fprintf(stderr,
                 "usage: coopctl sweep SCENARIO --grid 'KEY=V1,V2;KEY2=...' [--duration S] "
                 "[--out DIR] [--time-mode realtime|lockstep]\n");
    return 2;
  }
  if (o.time_mode != "realtime" && o.time_mode != "lockstep") {
    std::fprintf(stderr, "coopctl sweep: error: --time-mode '%s' is not realtime or lockstep\n",
                 o.time_mode.c_str());
    return 2;
  }
  if (!(o.duration_s > 0.0 && o.duration_s <= 3600.0)) {
    std::fprintf(stderr, "coopctl sweep: error: --duration must be in (0, 3600] s\n");
    return 2;
  }
  const std::string scenario_path = parser.positional()[0];
  scenario::Scenario base;
  try {
    base = scenario::load_scenario_file(scenario_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl sweep: %s\n", e.what());
    return 1;
  }
  std::vector<sweep::Axis> axes;
  std::vector<sweep::Cell> cells;
  try {
    axes = sweep::parse_grid(o.grid);
    sweep::check_grid(base, axes);
    cells = sweep::enumerate_cells(axes);
    LaunchOptions lo;
    lo.time_mode = o.time_mode;
    lo.bin_dir = "/";
    for (const auto& c : cells) {
      plan_team(sweep::cell_scenario(base, c, "cell " + c.name),
                lo);  // e.g. best effort in lockstep
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coopctl sweep: error: --grid: %s\n", e.what());
    return 2;
  }
  const fs::path dir =
      o.out.empty() ? fs::path("runs") / (base.name() + "-sweep-" + timestamp()) : fs::path(o.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "coopctl sweep: cannot create %s: %s\n", dir.c_str(),
                 ec.message().c_str());
    return 1;
  }
  runtime::StopFlag stop;
  runtime::SignalStopper stopper(stop);
  std::printf("sweep '%s': %zu cell(s) x %.1f s (%s), domain %d, folder %s\n", base.name().c_str(),
              cells.size(), o.duration_s, o.time_mode.c_str(), o.domain, fs::absolute(dir).c_str());
  std::fflush(stdout);
  const std::string load_before = [] {
    std::ifstream f("/proc/loadavg");
    std::string s;
    std::getline(f, s);
    return s;
  }();
  std::vector<sweep::CellResult> results;
  int failed = 0;
  for (const auto& cell : cells) {
    if (stop.requested()) break;
    std::printf("[sweep] cell %zu/%zu %s ...\n", cell.index, cells.size(), cell.label.c_str());
    std::fflush(stdout);
    sweep::CellResult r = run_cell(base, cell, o, dir, stop);
    if (r.status != "ok") {
      ++failed;
      spdlog::error("sweep cell {} ({}): {}; see {}", cell.name, cell.label, r.status,
                    (dir / cell.name / "launch.log").string());
    }
    std::printf(
        "[sweep] cell %zu/%zu %s: %s in %.1f s, %llu samples, %llu lost, chain p50 %.2f ms\n",
        cell.index, cells.size(), cell.label.c_str(), r.status.c_str(), r.wall_s,
        static_cast<unsigned long long>(r.samples), static_cast<unsigned long long>(r.lost),
        r.chain_us.p50 / 1e3);
    std::fflush(stdout);
    results.push_back(std::move(r));
    write_text(dir / "sweep.csv", sweep::to_csv(axes, results));  // partial results survive
  }
  write_text(dir / "sweep.dat", sweep::plot_data(results));
  write_text(dir / "plot.gp", sweep::plot_script(base.name() + " sweep"));
  std::size_t plots = 0;
  const std::string cmd = "cd '" + dir.string() + "' && gnuplot plot.gp 2>gnuplot.log";
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0 && std::system(cmd.c_str()) == 0) {
    for (const auto& png : sweep::plot_files()) plots += fs::exists(dir / png) ? 1 : 0;
  } else {
    spdlog::warn("coopctl sweep: gnuplot not available or failed (see {}): no plots",
                 (dir / "gnuplot.log").string());
  }
  std::ifstream loadavg("/proc/loadavg");
  std::string load_after;
  std::getline(loadavg, load_after);
  const std::string table = sweep::format_table(results);
  write_text(dir / "table.txt",
             "load average before: " + load_before + "\nafter: " + load_after + "\n" + table);
  std::printf("\n%s", table.c_str());
  std::printf("load average before %s, after %s\n", load_before.c_str(), load_after.c_str());
  std::printf("sweep: %s/sweep.csv (%zu rows), %zu plot(s)\n", fs::absolute(dir).c_str(),
              results.size(), plots);
  return failed == 0 && results.size() == cells.size() ? 0 : 1;
}

}  // namespace coop::coopctl
