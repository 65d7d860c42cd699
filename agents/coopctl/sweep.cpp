#include "sweep.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "coop/runtime/qos_settings.hpp"

namespace coop::coopctl::sweep {
namespace {

namespace pb = google::protobuf;

constexpr std::size_t kMaxCells = 1000;
constexpr double kPi = 3.14159265358979323846;

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = s.find(sep, start);
    out.push_back(trim(s.substr(start, at == std::string_view::npos ? at : at - start)));
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return out;
}

std::string last_component(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

bool is_number(const std::string& v) {
  if (v.empty()) return false;
  char* end = nullptr;
  std::strtod(v.c_str(), &end);
  return end == v.c_str() + v.size();
}

double parse_double(const std::string& key, const std::string& value) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE ||
      !std::isfinite(v)) {
    throw SweepError(key + ": '" + value + "' is not a finite number");
  }
  return v;
}

long long parse_integer(const std::string& key, const std::string& value, long long lo,
                        long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE || v < lo || v > hi) {
    throw SweepError(key + ": '" + value + "' is not an integer in " + std::to_string(lo) + ".." +
                     std::to_string(hi));
  }
  return v;
}

std::string field_names(const pb::Descriptor* d) {
  std::string out;
  for (int i = 0; i < d->field_count(); ++i) {
    out += (out.empty() ? "" : ", ") + d->field(i)->name();
  }
  return out;
}

/// Sets a scalar field from text, by its type.
void set_scalar(pb::Message* m, const pb::FieldDescriptor* f, const std::string& key,
                const std::string& value) {
  const pb::Reflection* r = m->GetReflection();
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      r->SetDouble(m, f, parse_double(key, value));
      break;
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      r->SetFloat(m, f, static_cast<float>(parse_double(key, value)));
      break;
    case pb::FieldDescriptor::CPPTYPE_INT32:
      r->SetInt32(m, f,
                  static_cast<std::int32_t>(
                      parse_integer(key, value, std::numeric_limits<std::int32_t>::min(),
                                    std::numeric_limits<std::int32_t>::max())));
      break;
    case pb::FieldDescriptor::CPPTYPE_INT64:
      r->SetInt64(m, f,
                  parse_integer(key, value, std::numeric_limits<long long>::min(),
                                std::numeric_limits<long long>::max()));
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      r->SetUInt32(m, f,
                   static_cast<std::uint32_t>(
                       parse_integer(key, value, 0, std::numeric_limits<std::uint32_t>::max())));
      break;
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      r->SetUInt64(m, f,
                   static_cast<std::uint64_t>(
                       parse_integer(key, value, 0, std::numeric_limits<long long>::max())));
      break;
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      if (value == "true" || value == "1") {
        r->SetBool(m, f, true);
      } else if (value == "false" || value == "0") {
        r->SetBool(m, f, false);
      } else {
        throw SweepError(key + ": '" + value + "' is not true or false");
      }
      break;
    case pb::FieldDescriptor::CPPTYPE_STRING:
      r->SetString(m, f, value);
      break;
    case pb::FieldDescriptor::CPPTYPE_ENUM: {
      const pb::EnumDescriptor* e = f->enum_type();
      const pb::EnumValueDescriptor* v = e->FindValueByName(upper(value));
      if (v == nullptr || v->number() == 0) {
        std::string names;
        for (int i = 0; i < e->value_count(); ++i) {
          if (e->value(i)->number() != 0)
            names += (names.empty() ? "" : ", ") + e->value(i)->name();
        }
        throw SweepError(key + ": '" + value + "' is not one of " + names);
      }
      r->SetEnum(m, f, v);
      break;
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      throw SweepError(key + ": is a message; give one of its fields (" +
                       field_names(f->message_type()) + ")");
  }
}

std::string fmt(double v, const char* format = "%.6g") {
  if (!std::isfinite(v)) return "";
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

const Hop* hop_of(const CellResult& r, const std::string& short_name) {
  const auto& hops = chain_hops();
  for (std::size_t k = 0; k < hops.size() && k < r.hops.size(); ++k) {
    if (hops[k].first == short_name) return &r.hops[k];
  }
  return nullptr;
}

bool ran(const CellResult& r) { return r.samples > 0; }

}  // namespace

std::vector<Axis> parse_grid(std::string_view spec) {
  if (trim(spec).empty()) {
    throw SweepError("--grid is empty (expected KEY=V1,V2;KEY2=V3,...)");
  }
  std::vector<Axis> axes;
  std::size_t cells = 1;
  for (const std::string& item : split(spec, ';')) {
    if (item.empty()) continue;  // "a=1;;b=2" or a trailing ';'
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw SweepError("'" + item + "' is not KEY=V1,V2,...");
    }
    Axis a;
    a.key = trim(std::string_view(item).substr(0, eq));
    if (a.key.empty()) {
      throw SweepError("'" + item + "': empty key");
    }
    for (const auto& other : axes) {
      if (other.key == a.key) throw SweepError(a.key + ": given twice");
    }
    for (const std::string& v : split(std::string_view(item).substr(eq + 1), ',')) {
      if (v.empty()) throw SweepError(a.key + ": empty value in '" + item + "'");
      if (std::find(a.values.begin(), a.values.end(), v) != a.values.end()) {
        throw SweepError(a.key + ": value '" + v + "' given twice");
      }
      a.values.push_back(v);
    }
    cells *= a.values.size();
    if (cells > kMaxCells) {
      throw SweepError("the grid has more than " + std::to_string(kMaxCells) + " cells");
    }
    axes.push_back(std::move(a));
  }
  if (axes.empty()) {
    throw SweepError("--grid has no KEY=VALUES item");
  }
  return axes;
}

std::vector<Cell> enumerate_cells(const std::vector<Axis>& axes) {
  std::size_t total = axes.empty() ? 0 : 1;
  for (const auto& a : axes) total *= a.values.size();
  std::vector<Cell> out;
  for (std::size_t i = 0; i < total; ++i) {
    Cell c;
    c.index = i + 1;
    std::size_t rest = i;
    std::vector<std::size_t> pick(axes.size());
    for (std::size_t k = axes.size(); k-- > 0;) {
      pick[k] = rest % axes[k].values.size();
      rest /= axes[k].values.size();
    }
    char prefix[16];
    std::snprintf(prefix, sizeof(prefix), "c%02zu", c.index);
    c.name = prefix;
    for (std::size_t k = 0; k < axes.size(); ++k) {
      const std::string& key = axes[k].key;
      const std::string& v = axes[k].values[pick[k]];
      c.values.emplace_back(key, v);
      const std::string field = last_component(key);
      c.name += "_" + field + "-" + v;
      const std::string shown = key == "ugvs" ? "n" + v : is_number(v) ? field + v : v;
      c.label += (c.label.empty() ? "" : " ") + shown;
    }
    out.push_back(std::move(c));
  }
  return out;
}

void set_team_size(scenario::Scenario& s, int n) {
  if (n < 1 || n > scenario::kMaxUgvs) {
    throw SweepError("ugvs: " + std::to_string(n) + " is outside 1.." +
                     std::to_string(scenario::kMaxUgvs));
  }
  const int n0 = s.ugvs_size();
  if (n == n0) return;
  double cx = 0.0;
  double cy = 0.0;
  for (const auto& u : s.ugvs()) {
    cx += u.position_m().x() / n0;
    cy += u.position_m().y() / n0;
  }
  double r0 = 0.0;
  for (const auto& u : s.ugvs()) {
    r0 += std::hypot(u.position_m().x() - cx, u.position_m().y() - cy) / n0;
  }
  if (!(r0 > 1e-6)) {
    r0 = s.mission().formation_radius_m() > 0.0 ? s.mission().formation_radius_m() : 0.5;
  }
  const double phi0 =
      n0 > 0 ? std::atan2(s.ugvs(0).position_m().y() - cy, s.ugvs(0).position_m().x() - cx) : 0.0;
  // Neighbours as far apart as in the scenario: chord 2 r sin(pi / N).
  double radius = r0;
  if (n0 >= 2 && n >= 2) {
    const double chord0 = 2.0 * r0 * std::sin(kPi / n0);
    radius = std::max(r0, chord0 / (2.0 * std::sin(kPi / n)));
  }
  const double k = radius / r0;
  s.clear_ugvs();
  for (int i = 0; i < n; ++i) {
    const double phi = phi0 + 2.0 * kPi * i / n;
    scenario::UgvSpec* u = s.add_ugvs();
    u->set_id(static_cast<std::uint32_t>(i + 1));
    u->mutable_position_m()->set_x(cx + radius * std::cos(phi));
    u->mutable_position_m()->set_y(cy + radius * std::sin(phi));
    u->set_heading_rad(std::remainder(phi, 2.0 * kPi));
  }
  if (k > 1.0) {
    if (s.has_mission()) {
      s.mutable_mission()->set_formation_radius_m(s.mission().formation_radius_m() * k);
    }
    auto* p = s.mutable_uav()->mutable_position_m();
    p->set_x(cx + (p->x() - cx) * k);
    p->set_y(cy + (p->y() - cy) * k);
    p->set_z(p->z() * k);
  }
}

void apply_setting(scenario::Scenario& s, const std::string& key, const std::string& value) {
  if (key == "ugvs") {
    set_team_size(s, static_cast<int>(parse_integer(key, value, 1, scenario::kMaxUgvs)));
    return;
  }
  const std::vector<std::string> parts = split(key, '.');
  pb::Message* m = &s;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const pb::Descriptor* d = m->GetDescriptor();
    const pb::FieldDescriptor* f = d->FindFieldByName(parts[i]);
    if (f == nullptr) {
      throw SweepError("unknown key '" + key + "': " + d->full_name() + " has no field '" +
                       parts[i] + "' (" + (i == 0 ? "ugvs, " : "") + field_names(d) + ")");
    }
    if (f->is_repeated()) {
      throw SweepError(key + ": '" + parts[i] + "' is a repeated field" +
                       (parts[i] == "ugvs" ? " (the team size is the key ugvs)" : ""));
    }
    if (i + 1 == parts.size()) {
      set_scalar(m, f, key, value);
      if (key == "qos.transport" || key == "qos.preset") {
        // The transport chooses the participant profile: it replaces the scenario's qos_profile.
        runtime::QosSettings q = scenario::qos_settings(s);
        try {
          q = runtime::resolve_qos_settings(q);
        } catch (const runtime::QosSettingsError&) {
          return;  // an unknown preset: the scenario's validation names it
        }
        if (!q.transport.empty()) s.clear_qos_profile();
      }
      return;
    }
    if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      throw SweepError("unknown key '" + key + "': '" + parts[i] + "' is not a message");
    }
    m = m->GetReflection()->MutableMessage(m, f);
  }
}

scenario::Scenario cell_scenario(const scenario::Scenario& base, const Cell& cell,
                                 const std::string& origin) {
  scenario::Scenario s = base;
  for (const auto& [key, value] : cell.values) {
    try {
      apply_setting(s, key, value);
    } catch (const SweepError& e) {
      throw SweepError("cell " + cell.name + ": " + e.what());
    }
  }
  char suffix[16];
  std::snprintf(suffix, sizeof(suffix), "_c%02zu", cell.index);
  s.set_name(base.name() + suffix);
  std::string text;
  pb::TextFormat::PrintToString(s, &text);
  return scenario::parse_scenario(text, origin);
}

void check_grid(const scenario::Scenario& base, const std::vector<Axis>& axes) {
  for (const Cell& c : enumerate_cells(axes)) {
    try {
      cell_scenario(base, c, "cell " + c.name);
    } catch (const scenario::ScenarioError& e) {
      throw SweepError(e.what());
    }
  }
}

const std::vector<std::pair<std::string, std::string>>& chain_hops() {
  static const std::vector<std::pair<std::string, std::string>> kHops = {
      {"camera", "coop/uav/camera"},
      {"estimates", "coop/localizer/estimates"},
      {"uav_cmd", "coop/uav/velocity_cmd"},
      {"ugv_cmd", "coop/ugv/velocity_cmd"},
      {"ugv_act", ""},  // coop/ugv/wheel_cmd or coop/sim/ugv_velocity
  };
  return kHops;
}

void fill_latency(const latency::Report& report, CellResult& r) {
  r.samples = 0;
  r.lost = 0;
  r.deadline_misses = 0;
  for (const auto& t : report.topics) {
    r.samples += t.samples;
    r.lost += t.lost;
    r.deadline_misses += t.deadline_misses;
  }
  r.loss_ratio = r.samples + r.lost > 0
                     ? static_cast<double>(r.lost) / static_cast<double>(r.samples + r.lost)
                     : 0.0;
  const latency::TopicFigures* wheel = report.find("coop/ugv/wheel_cmd");
  r.chain_topic =
      wheel != nullptr && wheel->derived > 0 ? "coop/ugv/wheel_cmd" : "coop/sim/ugv_velocity";
  r.hops.clear();
  for (const auto& [name, topic] : chain_hops()) {
    Hop h;
    h.topic = topic.empty() ? r.chain_topic : topic;
    if (const latency::TopicFigures* t = report.find(h.topic)) {
      h.us = t->hop_us;
      h.lost = t->lost;
    }
    r.hops.push_back(h);
  }
  const latency::TopicFigures* cmd = report.find("coop/ugv/velocity_cmd");
  r.command_us = cmd != nullptr && cmd->derived > 0 ? cmd->e2e_us : latency::Distribution{};
  const latency::TopicFigures* act = report.find(r.chain_topic);
  r.chain_us = act != nullptr && act->derived > 0 ? act->e2e_us : latency::Distribution{};
}

std::vector<std::string> csv_columns(const std::vector<Axis>& axes) {
  std::vector<std::string> c = {"cell", "label"};
  for (const auto& a : axes) c.push_back(a.key);
  for (const char* n :
       {"status", "exit_code", "wall_s", "samples", "lost", "loss_ratio", "deadline_misses"}) {
    c.emplace_back(n);
  }
  for (const auto& [name, topic] : chain_hops()) {
    for (const char* q : {"p50", "p90", "p99", "max"}) c.push_back(name + "_hop_" + q + "_us");
    c.push_back(name + "_lost");
  }
  for (const char* q : {"p50", "p90", "p99", "max"}) {
    c.push_back(std::string("cmd_e2e_") + q + "_us");
  }
  c.emplace_back("chain_topic");
  for (const char* q : {"p50", "p90", "p99", "max"})
    c.push_back(std::string("chain_e2e_") + q + "_us");
  for (const char* n :
       {"ep_initial", "ep_final", "es_initial", "es_final", "ep_max_oa", "es_max_oa",
        "min_clearance_m", "records", "probe_writers", "probe_camera_reliability",
        "probe_ugv_cmd_deadline_ms", "probe_ugv_oa_lease_ms"}) {
    c.emplace_back(n);
  }
  return c;
}

std::string to_csv(const std::vector<Axis>& axes, const std::vector<CellResult>& results) {
  std::ostringstream out;
  const auto columns = csv_columns(axes);
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
  const auto dist = [](const latency::Distribution& d) {
    if (d.count == 0) return std::string(",,,");
    return fmt(d.p50) + "," + fmt(d.p90) + "," + fmt(d.p99) + "," + fmt(d.max);
  };
  for (const CellResult& r : results) {
    std::vector<std::string> row = {r.cell.name, csv_field(r.cell.label)};
    for (const auto& a : axes) {
      std::string v;
      for (const auto& [k, value] : r.cell.values) {
        if (k == a.key) v = value;
      }
      row.push_back(csv_field(v));
    }
    const bool measured = ran(r);
    row.push_back(csv_field(r.status));
    row.push_back(std::to_string(r.exit_code));
    row.push_back(fmt(r.wall_s, "%.1f"));
    row.push_back(measured ? std::to_string(r.samples) : "");
    row.push_back(measured ? std::to_string(r.lost) : "");
    row.push_back(measured ? fmt(r.loss_ratio) : "");
    row.push_back(measured ? std::to_string(r.deadline_misses) : "");
    for (std::size_t k = 0; k < chain_hops().size(); ++k) {
      const Hop* h = k < r.hops.size() ? &r.hops[k] : nullptr;
      row.push_back(h != nullptr ? dist(h->us) : ",,,");
      row.push_back(h != nullptr && h->us.count > 0 ? std::to_string(h->lost) : "");
    }
    row.push_back(dist(r.command_us));
    row.push_back(measured ? r.chain_topic : "");
    row.push_back(dist(r.chain_us));
    const summary::RunSummary& s = r.summary;
    const bool task = s.records() > 0;
    for (double v :
         {s.ep_norm_initial(), s.ep_norm_final(), s.es_norm_initial(), s.es_norm_final(),
          s.ep_norm_max_during_oa(), s.es_norm_max_during_oa(), s.min_obstacle_clearance_m()}) {
      row.push_back(task ? fmt(v) : "");
    }
    row.push_back(task ? std::to_string(s.records()) : "");
    row.push_back(r.probe.ran ? std::to_string(r.probe.writers) : "");
    row.push_back(r.probe.camera_reliability);
    row.push_back(r.probe.ugv_cmd_deadline_ms >= 0.0 ? fmt(r.probe.ugv_cmd_deadline_ms) : "");
    row.push_back(r.probe.ugv_oa_lease_ms >= 0.0 ? fmt(r.probe.ugv_oa_lease_ms) : "");
    for (std::size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << row[i];
    out << '\n';
  }
  return out.str();
}

std::string format_table(const std::vector<CellResult>& results) {
  std::size_t width = 8;
  for (const auto& r : results) width = std::max(width, r.cell.label.size());
  const int w = static_cast<int>(width);
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line),
                "%-4s %-*s %-8s | e2e to ugv_cmd | e2e to ugv_act | camera hop us | ugv_cmd hop us "
                "|    lost  dl miss | |e_p| final |e_s| final\n",
                "cell", w, "settings", "status");
  out << line;
  std::snprintf(line, sizeof(line),
                "%-4s %-*s %-8s | %6s %6s ms | %6s %6s ms | %6s %6s | %6s %6s  |\n", "", w, "", "",
                "p50", "p99", "p50", "p99", "p50", "p99", "p50", "p99");
  out << line;
  const auto v = [](bool ok, double x, const char* f) { return ok ? fmt(x, f) : std::string("-"); };
  for (const CellResult& r : results) {
    const Hop* cam = hop_of(r, "camera");
    const Hop* cmd = hop_of(r, "ugv_cmd");
    const bool has_cam = cam != nullptr && cam->us.count > 0;
    const bool has_cmd = cmd != nullptr && cmd->us.count > 0;
    const bool task = r.summary.records() > 0;
    const std::string status = r.status.substr(0, 8);
    std::snprintf(
        line, sizeof(line),
        "%-4zu %-*s %-8s | %6s %6s    | %6s %6s    | %6s %6s | %6s %6s  | %7s %8s | %10s %10s\n",
        r.cell.index, w, r.cell.label.c_str(), status.c_str(),
        v(r.command_us.count > 0, r.command_us.p50 / 1e3, "%.2f").c_str(),
        v(r.command_us.count > 0, r.command_us.p99 / 1e3, "%.2f").c_str(),
        v(r.chain_us.count > 0, r.chain_us.p50 / 1e3, "%.2f").c_str(),
        v(r.chain_us.count > 0, r.chain_us.p99 / 1e3, "%.2f").c_str(),
        v(has_cam, has_cam ? cam->us.p50 : 0.0, "%.0f").c_str(),
        v(has_cam, has_cam ? cam->us.p99 : 0.0, "%.0f").c_str(),
        v(has_cmd, has_cmd ? cmd->us.p50 : 0.0, "%.0f").c_str(),
        v(has_cmd, has_cmd ? cmd->us.p99 : 0.0, "%.0f").c_str(),
        ran(r) ? std::to_string(r.lost).c_str() : "-",
        ran(r) ? std::to_string(r.deadline_misses).c_str() : "-",
        v(task, r.summary.ep_norm_final(), "%.3g").c_str(),
        v(task, r.summary.es_norm_final(), "%.3g").c_str());
    out << line;
  }
  for (const CellResult& r : results) {
    if (r.status != "ok") {
      out << "cell " << r.cell.index << " (" << r.cell.name << "): " << r.status << '\n';
    }
  }
  return out.str();
}

std::string plot_data(const std::vector<CellResult>& results) {
  std::ostringstream out;
  out << "# index\tlabel\tchain_p50_ms\tchain_p90_ms\tchain_p99_ms\tchain_max_ms";
  for (const auto& [name, topic] : chain_hops())
    out << '\t' << name << "_p50_us\t" << name << "_p99_us";
  out << "\tep_final\tes_final\tep_max_oa\tes_max_oa\tlost\tdeadline_misses\tcmd_p50_ms\tcmd_p99_"
         "ms\n";
  const auto num = [](bool ok, double v) {
    return ok && std::isfinite(v) ? fmt(v) : std::string("NaN");
  };
  for (const CellResult& r : results) {
    std::string label = r.cell.label;
    std::replace(label.begin(), label.end(), ' ', '/');
    std::replace(label.begin(), label.end(), '\t', '/');
    const bool chain = r.chain_us.count > 0;
    out << r.cell.index << '\t' << label << '\t' << num(chain, r.chain_us.p50 / 1e3) << '\t'
        << num(chain, r.chain_us.p90 / 1e3) << '\t' << num(chain, r.chain_us.p99 / 1e3) << '\t'
        << num(chain, r.chain_us.max / 1e3);
    for (std::size_t k = 0; k < chain_hops().size(); ++k) {
      const bool ok = k < r.hops.size() && r.hops[k].us.count > 0;
      out << '\t' << num(ok, ok ? r.hops[k].us.p50 : 0.0) << '\t'
          << num(ok, ok ? r.hops[k].us.p99 : 0.0);
    }
    const bool task = r.summary.records() > 0;
    // log-scale axes: a zero error is drawn as missing
    const auto pos = [&](double v) { return num(task && v > 0.0, v); };
    out << '\t' << pos(r.summary.ep_norm_final()) << '\t' << pos(r.summary.es_norm_final()) << '\t'
        << pos(r.summary.ep_norm_max_during_oa()) << '\t' << pos(r.summary.es_norm_max_during_oa())
        << '\t' << num(ran(r), static_cast<double>(r.lost)) << '\t'
        << num(ran(r), static_cast<double>(r.deadline_misses)) << '\t'
        << num(r.command_us.count > 0, r.command_us.p50 / 1e3) << '\t'
        << num(r.command_us.count > 0, r.command_us.p99 / 1e3) << '\n';
  }
  return out.str();
}

const std::vector<std::string>& plot_files() {
  static const std::vector<std::string> kFiles = {"latency.png", "hops.png", "task_error.png"};
  return kFiles;
}

std::string plot_script(const std::string& title) {
  std::string t = title;
  std::replace(t.begin(), t.end(), '\'', ' ');
  std::ostringstream f;
  f << "set terminal png size 1100,620 font ',10' noenhanced\n"
       "set datafile separator '\\t'\nset datafile missing 'NaN'\n"
       "set grid\nset key outside right\nset xtics rotate by -35\nset logscale y\n"
       "set style data linespoints\nset xlabel 'cell (settings)'\nset offsets 0.3, 0.3, 0, 0\n";
  f << "set output 'latency.png'\nset title '" << t
    << ": end to end from the camera sample'\nset ylabel 'ms'\n"
       "plot 'sweep.dat' u 1:3:xtic(2) t 'to actuation p50' pt 7, '' u 1:4 t 'to actuation p90' "
       "pt 7, '' u 1:5 t 'to actuation p99' pt 7, '' u 1:6 t 'to actuation max' pt 7, '' u 1:23 t "
       "'to UGV command p50' pt 5, '' u 1:24 t 'to UGV command p99' pt 5\n";
  f << "set output 'hops.png'\nset title '" << t
    << ": hop latency (publish -> recorder), p50 filled thick, p99 open thin'\nset ylabel "
       "'us'\nplot ";
  int col = 7;
  int color = 1;
  bool first = true;
  for (const auto& [name, topic] : chain_hops()) {
    f << (first ? "" : ", ") << "'sweep.dat' u 1:" << col << (first ? ":xtic(2)" : "") << " t '"
      << name << " p50' lc " << color << " lw 2 pt 7, '' u 1:" << col + 1 << " t '" << name
      << " p99' lc " << color << " lw 1 pt 6";
    col += 2;
    ++color;
    first = false;
  }
  f << "\n";
  f << "set output 'task_error.png'\nset title '" << t
    << ": task error at the end of each run'\nset ylabel 'error'\n"
       "plot 'sweep.dat' u 1:"
    << col << ":xtic(2) t '|e_p| final' pt 7, '' u 1:" << col + 1
    << " t '|e_s| final (m^2)' pt 7, '' u 1:" << col + 2
    << " t 'max |e_p| in OA' pt 5, '' u 1:" << col + 3 << " t 'max |e_s| in OA (m^2)' pt 5\n";
  return f.str();
}

}  // namespace coop::coopctl::sweep
