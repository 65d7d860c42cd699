#include "coop/scenario/scenario.hpp"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include "coop/runtime/realtime.hpp"

namespace coop::scenario {
namespace {

namespace pb = google::protobuf;

class Collector : public pb::io::ErrorCollector {
 public:
  explicit Collector(std::string origin) : origin_(std::move(origin)) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (first_.empty()) {
      first_ = origin_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
               message;
    }
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string origin_;
  std::string first_;
};

/// Finds where a field was written, for messages about values.
class Locator {
 public:
  Locator(std::string origin, const pb::TextFormat::ParseInfoTree& tree)
      : origin_(std::move(origin)), tree_(tree) {}

  /// `path` is a list of (field name, index) from the root message.
  [[noreturn]] void fail(const pb::Message& root,
                         const std::vector<std::pair<std::string, int>>& path,
                         const std::string& problem) const {
    const pb::TextFormat::ParseInfoTree* tree = &tree_;
    const pb::Descriptor* desc = root.GetDescriptor();
    pb::TextFormat::ParseLocation loc;
    std::string dotted;
    for (std::size_t k = 0; k < path.size() && tree != nullptr && desc != nullptr; ++k) {
      const pb::FieldDescriptor* field = desc->FindFieldByName(path[k].first);
      if (field == nullptr) {
        break;
      }
      const int index = field->is_repeated() ? path[k].second : -1;
      const pb::TextFormat::ParseLocation here = tree->GetLocation(field, index);
      if (here.line >= 0) {
        loc = here;
      }
      dotted += (dotted.empty() ? "" : ".") + path[k].first +
                (field->is_repeated() ? "[" + std::to_string(path[k].second) + "]" : "");
      if (field->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
        tree = tree->GetTreeForNested(field, index);
        desc = field->message_type();
      } else {
        tree = nullptr;
      }
    }
    std::string where = origin_;
    if (loc.line >= 0) {
      where += ":" + std::to_string(loc.line + 1) + ":" + std::to_string(loc.column + 1);
    }
    throw ScenarioError(where + ": " + dotted + ": " + problem);
  }

 private:
  std::string origin_;
  const pb::TextFormat::ParseInfoTree& tree_;
};

using Path = std::vector<std::pair<std::string, int>>;

/// Fields 22-23: the hosts of a team spread over several machines and the placement of its
/// processes. Which patterns match which process is checked by coopctl against the plan.
template <class Check>
void validate_hosts(const Scenario& s, const Check& check) {
  std::set<std::string> names;
  std::set<std::string> addresses;
  int servers = 0;
  for (int i = 0; i < s.hosts_size(); ++i) {
    const Host& h = s.hosts(i);
    const bool name_ok =
        !h.name().empty() && h.name().size() <= 31 &&
        std::all_of(h.name().begin(), h.name().end(), [](char c) {
          return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
        });
    check(name_ok, {{"hosts", i}, {"name", -1}},
          "must be 1-31 characters among A-Z a-z 0-9 _ - (it names the host's coopctl host)");
    check(names.insert(h.name()).second, {{"hosts", i}, {"name", -1}},
          "duplicate host name '" + h.name() + "'");
    in_addr addr{};
    const bool parsed = ::inet_pton(AF_INET, h.address().c_str(), &addr) == 1;
    const std::uint32_t a = ntohl(addr.s_addr);
    check(parsed, {{"hosts", i}, {"address", -1}},
          "'" + h.address() + "' is not an IPv4 address (dotted quad)");
    check(a != 0 && (a >> 28) != 0xE && a != 0xFFFFFFFFu, {{"hosts", i}, {"address", -1}},
          "must be a unicast address (not 0.0.0.0, multicast or broadcast)");
    check(addresses.insert(h.address()).second, {{"hosts", i}, {"address", -1}},
          "two hosts have the address " + h.address());
    // A loopback host is this machine: a one-machine team with a discovery server.
    check(!is_loopback_address(h.address()) || s.hosts_size() == 1, {{"hosts", i}, {"address", -1}},
          "a loopback address (127.x) is this machine: it must be the scenario's only host");
    check(h.discovery_server_port() <= 65535, {{"hosts", i}, {"discovery_server_port", -1}},
          "must be a UDP port (1..65535; 0 = no discovery server on this host)");
    servers += h.discovery_server_port() > 0 ? 1 : 0;
    check(servers <= 8, {{"hosts", i}, {"discovery_server_port", -1}},
          "at most 8 discovery servers");
  }
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  for (int i = 0; i < s.placement_size(); ++i) {
    const Placement& p = s.placement(i);
    check(!p.process().empty(), {{"placement", i}, {"process", -1}},
          "must be a process name or glob (ugv_*, sim)");
    check(!s.hosts().empty(), {{"placement", i}, {"host", -1}},
          "the scenario lists no hosts (add hosts { name address })");
    check(names.count(p.host()) == 1, {{"placement", i}, {"host", -1}},
          "unknown host '" + p.host() + "' (hosts: " + known + ")");
  }
}

/// Field 24: real-time scheduling. Which globs match which process is checked by coopctl.
template <class Check>
void validate_scheduling(const Scenario& s, const Check& check) {
  for (int i = 0; i < s.scheduling_size(); ++i) {
    const Scheduling& e = s.scheduling(i);
    check(!e.process().empty(), {{"scheduling", i}, {"process", -1}},
          "must be a process name or glob (ugv_*, sim)");
    check(e.fifo_priority() <= static_cast<std::uint32_t>(runtime::kMaxFifoPriority),
          {{"scheduling", i}, {"fifo_priority", -1}},
          "must be 1.." + std::to_string(runtime::kMaxFifoPriority) +
              " (99 is left to the kernel's own threads; 0: the normal policy)");
    if (!e.cpus().empty()) {
      std::string why;
      try {
        runtime::parse_cpu_list(e.cpus());
      } catch (const std::invalid_argument& bad) {
        why = bad.what();
      }
      check(why.empty(), {{"scheduling", i}, {"cpus", -1}}, why);
    }
  }
}

/// Field 21: the endpoint QoS settings, checked by the same rules as the agents' --qos.
template <class Check>
void validate_qos(const Scenario& s, const Check& check) {
  if (!s.has_qos()) {
    return;
  }
  const QosSettings& q = s.qos();
  check(QosSettings::Reliability_IsValid(q.reliability()), {{"qos", -1}, {"reliability", -1}},
        "must be BEST_EFFORT or RELIABLE");
  check(QosSettings::Transport_IsValid(q.transport()), {{"qos", -1}, {"transport", -1}},
        "must be SHM_UDP, UDP or SHM");
  try {
    runtime::validate_qos_settings(qos_settings(s));
  } catch (const runtime::QosSettingsError& e) {
    // "key: problem", the key being the field's name
    const std::string what = e.what();
    const std::size_t colon = what.find(": ");
    check(false, {{"qos", -1}, {what.substr(0, colon), -1}},
          colon == std::string::npos ? what : what.substr(colon + 2));
  }
  const std::string transport = participant_profile(s);
  check(q.transport() == QosSettings::TRANSPORT_UNSPECIFIED || s.qos_profile().empty() ||
            transport == s.qos_profile(),
        {{"qos", -1}, {"transport", -1}},
        "runs on participant profile '" + transport + "', but qos_profile says '" +
            s.qos_profile() + "' (set one of them)");
}

void validate(const Scenario& s, const Locator& at) {
  const auto finite = [](double v) { return std::isfinite(v); };
  const auto check = [&](bool ok, const Path& path, const std::string& problem) {
    if (!ok) {
      at.fail(s, path, problem);
    }
  };
  check(!s.name().empty(), {{"name", -1}}, "must be set");
  check(s.ugvs_size() <= kMaxUgvs, {{"ugvs", kMaxUgvs}},
        "at most " + std::to_string(kMaxUgvs) + " UGVs (the DDS types' bound)");
  check(finite(s.uav().position_m().x()) && finite(s.uav().position_m().y()) &&
            finite(s.uav().position_m().z()),
        {{"uav", -1}, {"position_m", -1}}, "must be finite");
  check(s.uav().position_m().z() >= 0.0, {{"uav", -1}, {"position_m", -1}, {"z", -1}},
        "must be >= 0 (the ground is z = 0)");
  std::set<std::uint32_t> ids;
  for (int i = 0; i < s.ugvs_size(); ++i) {
    const UgvSpec& u = s.ugvs(i);
    check(u.id() > 0, {{"ugvs", i}, {"id", -1}}, "must be > 0");
    check(ids.insert(u.id()).second, {{"ugvs", i}, {"id", -1}},
          "duplicate robot id " + std::to_string(u.id()));
    check(finite(u.position_m().x()) && finite(u.position_m().y()) && finite(u.heading_rad()),
          {{"ugvs", i}, {"position_m", -1}}, "must be finite");
  }
  check(s.obstacles_size() <= kMaxObstacles, {{"obstacles", kMaxObstacles}},
        "at most " + std::to_string(kMaxObstacles) + " obstacles (the DDS types' bound)");
  for (int i = 0; i < s.obstacles_size(); ++i) {
    const Obstacle& o = s.obstacles(i);
    check(finite(o.center_m().x()) && finite(o.center_m().y()),
          {{"obstacles", i}, {"center_m", -1}}, "must be finite");
    check(finite(o.radius_m()) && o.radius_m() > 0.0, {{"obstacles", i}, {"radius_m", -1}},
          "must be > 0");
  }
  const SensorNoise& n = s.noise();
  const pb::Reflection* noise_refl = n.GetReflection();
  const pb::Descriptor* noise_desc = n.GetDescriptor();
  for (int f = 0; f < noise_desc->field_count(); ++f) {
    const pb::FieldDescriptor* field = noise_desc->field(f);
    if (!noise_refl->HasField(n, field)) {
      continue;
    }
    const double value = noise_refl->GetDouble(n, field);
    const bool probability = field->name() == "camera_miss_probability";
    check(finite(value) && value >= 0.0 && (!probability || value <= 1.0),
          {{"noise", -1}, {field->name(), -1}}, probability ? "must be in [0, 1]" : "must be >= 0");
  }
  const Rates& r = s.rates();
  const pb::Reflection* rates_refl = r.GetReflection();
  const pb::Descriptor* rates_desc = r.GetDescriptor();
  for (int f = 0; f < rates_desc->field_count(); ++f) {
    const pb::FieldDescriptor* field = rates_desc->field(f);
    if (!rates_refl->HasField(r, field)) {
      continue;
    }
    const double value = rates_refl->GetDouble(r, field);
    check(finite(value) && value > 0.0 && value <= 100000.0, {{"rates", -1}, {field->name(), -1}},
          "must be a rate in (0, 100000] Hz");
  }
  const SensorPhases& ph = s.sensor_phases();
  const pb::Reflection* phases_refl = ph.GetReflection();
  const pb::Descriptor* phases_desc = ph.GetDescriptor();
  for (int f = 0; f < phases_desc->field_count(); ++f) {
    const pb::FieldDescriptor* field = phases_desc->field(f);
    if (phases_refl->HasField(ph, field)) {
      const double value = phases_refl->GetDouble(ph, field);
      check(finite(value) && value >= 0.0 && value < 1.0,
            {{"sensor_phases", -1}, {field->name(), -1}},
            "must be in [0, 1) s (and below the sensor's period)");
    }
  }
  if (s.has_command_timeout_s()) {
    check(finite(s.command_timeout_s()) && s.command_timeout_s() > 0.0, {{"command_timeout_s", -1}},
          "must be > 0");
  }
  const Wind& w = s.wind();
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"turbulence_sigma_m_s", w.turbulence_sigma_m_s()},
        {"turbulence_time_constant_s", w.turbulence_time_constant_s()},
        {"gust_rate_hz", w.gust_rate_hz()},
        {"gust_peak_m_s", w.gust_peak_m_s()},
        {"gust_duration_s", w.gust_duration_s()}}) {
    check(finite(value) && value >= 0.0, {{"wind", -1}, {field, -1}}, "must be >= 0");
  }
  check(finite(s.duration_s()) && s.duration_s() >= 0.0, {{"duration_s", -1}}, "must be >= 0");
  const auto signal_ok = [](const std::string& sig) {
    return sig.empty() || sig == "KILL" || sig == "TERM" || sig == "STOP" || sig == "CONT";
  };
  for (int i = 0; i < s.faults_size(); ++i) {
    const Fault& f = s.faults(i);
    check(finite(f.at_s()) && f.at_s() >= 0.0, {{"faults", i}, {"at_s", -1}}, "must be >= 0");
    check(!f.target().empty(), {{"faults", i}, {"target", -1}}, "must name a process or role:id");
    check(signal_ok(f.signal()), {{"faults", i}, {"signal", -1}},
          "must be KILL, TERM, STOP or CONT");
    if (f.has_restart_after_s()) {
      check(finite(f.restart_after_s()) && f.restart_after_s() >= 0.0,
            {{"faults", i}, {"restart_after_s", -1}}, "must be >= 0");
    }
  }
  if (s.has_campaign()) {
    const FaultCampaign& c = s.campaign();
    const Path at = {{"campaign", -1}};
    const auto field = [&](const char* name) {
      Path p = at;
      p.push_back({name, -1});
      return p;
    };
    check(c.events() <= 1000, field("events"), "at most 1000 events");
    for (int k = 0; k < c.signals_size(); ++k) {
      check(signal_ok(c.signals(k)) && !c.signals(k).empty(), {{"campaign", -1}, {"signals", k}},
            "must be KILL, TERM, STOP or CONT");
    }
    check(finite(c.start_s()) && c.start_s() >= 0.0, field("start_s"), "must be >= 0");
    check(finite(c.end_s()) && c.end_s() >= 0.0, field("end_s"), "must be >= 0");
    check(finite(c.min_spacing_s()) && c.min_spacing_s() >= 0.0, field("min_spacing_s"),
          "must be >= 0");
    check(finite(c.restart_after_s()) && c.restart_after_s() >= 0.0, field("restart_after_s"),
          "must be >= 0");
  }
  validate_hosts(s, check);
  validate_qos(s, check);
  validate_scheduling(s, check);
  if (s.has_mission()) {
    const Mission& m = s.mission();
    check(finite(m.gamma_star()) && m.gamma_star() > 0.0, {{"mission", -1}, {"gamma_star", -1}},
          "must be > 0");
    check(finite(m.formation_radius_m()) && m.formation_radius_m() >= 0.0,
          {{"mission", -1}, {"formation_radius_m", -1}}, "must be >= 0");
    check(finite(m.k_p().x()) && finite(m.k_p().y()) && finite(m.k_p().z()) && m.k_p().x() > 0 &&
              m.k_p().y() > 0 && m.k_p().z() > 0,
          {{"mission", -1}, {"k_p", -1}}, "every component must be > 0");
    check(finite(m.k_s()) && m.k_s() >= 0.0, {{"mission", -1}, {"k_s", -1}}, "must be >= 0");
    check(finite(m.k_oa_s_m()) && m.k_oa_s_m() >= 0.0, {{"mission", -1}, {"k_oa_s_m", -1}},
          "must be >= 0");
  }
}

}  // namespace

runtime::QosSettings qos_settings(const Scenario& s) {
  runtime::QosSettings out;
  const QosSettings& q = s.qos();
  out.preset = q.preset();
  if (q.reliability() == QosSettings::BEST_EFFORT) out.reliable = false;
  if (q.reliability() == QosSettings::RELIABLE) out.reliable = true;
  if (q.has_depth()) out.depth = static_cast<int>(std::min<std::uint32_t>(q.depth(), 1u << 30));
  if (q.has_deadline_scale()) out.deadline_scale = q.deadline_scale();
  if (q.has_deadline_ms()) out.deadline_ms = q.deadline_ms();
  if (q.has_lease_ms()) out.lease_ms = q.lease_ms();
  switch (q.transport()) {
    case QosSettings::SHM_UDP:
      out.transport = "shm_udp";
      break;
    case QosSettings::UDP:
      out.transport = "udp";
      break;
    case QosSettings::SHM:
      out.transport = "shm";
      break;
    default:
      break;
  }
  return out;
}

std::string participant_profile(const Scenario& s) {
  runtime::QosSettings q = qos_settings(s);
  try {
    q = runtime::resolve_qos_settings(q);  // a preset may name the transport
  } catch (const runtime::QosSettingsError&) {
    // an unknown preset: validation reports it
  }
  const std::string from_transport = runtime::transport_profile(q.transport);
  return from_transport.empty() ? s.qos_profile() : from_transport;
}

Scenario parse_scenario(const std::string& text, const std::string& origin) {
  Scenario s;
  pb::TextFormat::Parser parser;
  Collector collector(origin);
  pb::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&collector);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &s)) {
    throw ScenarioError(collector.first().empty() ? origin + ": cannot parse" : collector.first());
  }
  validate(s, Locator(origin, tree));
  return s;
}

Scenario load_scenario_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw ScenarioError(path + ": cannot open the scenario file");
  }
  std::stringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), path);
}

bool is_loopback_address(const std::string& ipv4) {
  in_addr addr{};
  return ::inet_pton(AF_INET, ipv4.c_str(), &addr) == 1 && (ntohl(addr.s_addr) >> 24) == 127;
}

}  // namespace coop::scenario
