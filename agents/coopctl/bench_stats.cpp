#include "bench_stats.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <utility>

namespace coop::coopctl::bench {
namespace {

/// "67.019us" -> 67.019 (microseconds); nullopt if it is not a number with a time unit.
std::optional<double> parse_time_us(const std::string& token) {
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end == token.c_str()) {
    return std::nullopt;
  }
  const std::string unit(end);
  if (unit == "us") return v;
  if (unit == "ns") return v / 1e3;
  if (unit == "ms") return v * 1e3;
  if (unit == "s") return v * 1e6;
  return std::nullopt;
}

std::optional<std::uint64_t> parse_count(const std::string& token) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(token.c_str(), &end, 10);
  if (end == token.c_str() || *end != '\0') {
    return std::nullopt;
  }
  return v;
}

}  // namespace

std::optional<DdsperfSecond> parse_ddsperf_line(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string t; in >> t;) {
    tokens.push_back(t);
  }
  // [pid] time peer size S mean X min X 50% X 90% X 99% X max X cnt N
  if (tokens.size() < 19 || tokens[0].front() != '[' || tokens[3] != "size") {
    return std::nullopt;
  }
  DdsperfSecond s;
  char* end = nullptr;
  s.time_s = std::strtod(tokens[1].c_str(), &end);
  bool have_count = false;
  int have_times = 0;
  for (std::size_t i = 3; i + 1 < tokens.size(); i += 2) {
    const std::string& key = tokens[i];
    const std::string& value = tokens[i + 1];
    if (key == "size" || key == "cnt") {
      const auto n = parse_count(value);
      if (!n) return std::nullopt;
      (key == "size" ? s.size : s.count) = *n;
      have_count = have_count || key == "cnt";
      continue;
    }
    const auto us = parse_time_us(value);
    if (!us) return std::nullopt;
    if (key == "mean") {
      s.mean_us = *us;
    } else if (key == "min") {
      s.min_us = *us;
    } else if (key == "50%") {
      s.p50_us = *us;
    } else if (key == "90%") {
      s.p90_us = *us;
    } else if (key == "99%") {
      s.p99_us = *us;
    } else if (key == "max") {
      s.max_us = *us;
    } else {
      continue;
    }
    ++have_times;
  }
  if (!have_count || have_times < 6) {
    return std::nullopt;
  }
  return s;
}

std::vector<DdsperfSecond> parse_ddsperf_output(const std::string& text) {
  std::vector<DdsperfSecond> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (auto s = parse_ddsperf_line(line)) {
      out.push_back(*s);
    }
  }
  return out;
}

latency::Distribution aggregate_ddsperf(const std::vector<DdsperfSecond>& seconds,
                                        std::size_t skip) {
  latency::Distribution d;
  if (seconds.size() <= skip) {
    return d;
  }
  double w = 0.0;
  bool first = true;
  for (std::size_t i = skip; i < seconds.size(); ++i) {
    const DdsperfSecond& s = seconds[i];
    if (s.count == 0) {
      continue;
    }
    const double n = static_cast<double>(s.count);
    d.count += s.count;
    d.p50 += n * s.p50_us;
    d.p90 += n * s.p90_us;
    d.p99 += n * s.p99_us;
    d.mean += n * s.mean_us;
    w += n;
    d.min = first ? s.min_us : std::min(d.min, s.min_us);
    d.max = first ? s.max_us : std::max(d.max, s.max_us);
    first = false;
  }
  if (w > 0.0) {
    d.p50 /= w;
    d.p90 /= w;
    d.p99 /= w;
    d.mean /= w;
  }
  d.std = std::numeric_limits<double>::quiet_NaN();  // not printed by ddsperf
  return d;
}

latency::Distribution halve(const latency::Distribution& rtt) {
  latency::Distribution d = rtt;
  d.min /= 2;
  d.p50 /= 2;
  d.p90 /= 2;
  d.p99 /= 2;
  d.max /= 2;
  d.mean /= 2;
  d.std /= 2;
  return d;
}

void Arrivals::arm(std::uint64_t base_seq, std::size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  base_ = base_seq;
  sent_ns_.assign(n, 0);
  figure_ns_.assign(n, -1);
}

void Arrivals::sent(std::uint64_t seq, std::int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (seq >= base_ && seq - base_ < sent_ns_.size()) sent_ns_[seq - base_] = t_ns;
}

void Arrivals::record(std::uint64_t seq, std::int64_t figure_ns) {
  ++returns_;
  if (seq >= base_ && seq - base_ < sent_ns_.size()) {
    const std::size_t i = seq - base_;
    if (sent_ns_[i] != 0 && figure_ns_[i] < 0) figure_ns_[i] = figure_ns;
  }
}

void Arrivals::echo(std::uint64_t seq, std::int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool measured = seq >= base_ && seq - base_ < sent_ns_.size();
  record(seq, measured ? t_ns - sent_ns_[seq - base_] : 0);
}

void Arrivals::arrived(std::uint64_t seq, std::int64_t latency_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  record(seq, latency_ns);
}

std::uint64_t Arrivals::returns() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return returns_;
}

std::vector<double> Arrivals::figures_us() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<double> out;
  for (std::int64_t v : figure_ns_) {
    if (v >= 0) out.push_back(static_cast<double>(v) / 1e3);
  }
  return out;
}

double stamp_to_s(std::int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

std::int64_t stamp_from_s(double t_s) { return std::llround(t_s * 1e9); }

const Result* find_result(const std::vector<Result>& results, const std::string& impl,
                          const std::string& qos, double rate_hz, int hops) {
  for (const Result& r : results) {
    if (r.impl == impl && r.qos == qos && r.rate_hz == rate_hz && r.hops == hops && r.ok) {
      return &r;
    }
  }
  return nullptr;
}

double ratio(double figure, double reference) {
  if (!std::isfinite(figure) || !std::isfinite(reference) || reference <= 0.0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return figure / reference;
}

namespace {

const char* impl_label(const std::string& impl) {
  if (impl == "ddsperf") return "cyclone ddsperf";
  if (impl == "fastdds_bare") return "fast dds, bare";
  if (impl == "coop") return "coop Writer/Reader";
  return impl.c_str();
}

std::string ratio_text(double r) {
  if (!std::isfinite(r)) {
    return "-";
  }
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", r);
  return buf;
}

/// The ratios of a row's one-way p50 and p99 to the bare probe's at its rate, QoS and hops.
std::pair<double, double> ratios_to_bare(const std::vector<Result>& results, const Result& r) {
  const Result* bare = find_result(results, "fastdds_bare", r.qos, r.rate_hz, r.hops);
  if (!r.ok || bare == nullptr) {
    return {NAN, NAN};
  }
  return {ratio(r.one_way_us.p50, bare->one_way_us.p50),
          ratio(r.one_way_us.p99, bare->one_way_us.p99)};
}

void table_header(std::ostringstream& out) {
  char line[256];
  std::snprintf(line, sizeof(line), "%-8s %-11s %-19s %8s %6s | %8s %8s %8s | %6s %6s\n", "rate",
                "qos", "implementation", "samples", "lost", "p50 us", "p99 us", "max us", "p50 x",
                "p99 x");
  out << line;
}

void table_row(std::ostringstream& out, const std::vector<Result>& results, const Result& r) {
  char line[512];
  const std::string rate = std::to_string(static_cast<int>(r.rate_hz)) + " Hz";
  const std::string qos = r.qos == "best_effort" ? "best effort" : r.qos;
  if (!r.ok) {
    std::snprintf(line, sizeof(line), "%-8s %-11s %-19s   not measured: %s\n", rate.c_str(),
                  qos.c_str(), impl_label(r.impl), r.note.c_str());
    out << line;
    return;
  }
  const auto [r50, r99] = ratios_to_bare(results, r);
  const std::uint64_t lost = r.sent > r.received ? r.sent - r.received : 0;
  std::snprintf(line, sizeof(line), "%-8s %-11s %-19s %8llu %6llu | %8.1f %8.1f %8.1f | %6s %6s\n",
                rate.c_str(), qos.c_str(), impl_label(r.impl),
                static_cast<unsigned long long>(r.received), static_cast<unsigned long long>(lost),
                r.one_way_us.p50, r.one_way_us.p99, r.one_way_us.max,
                r.impl == "fastdds_bare" ? "1" : ratio_text(r50).c_str(),
                r.impl == "fastdds_bare" ? "1" : ratio_text(r99).c_str());
  out << line;
}

}  // namespace

std::string format_table(const std::vector<Result>& results, const Conditions& c) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line),
                "bench: one hop = RTT/2 by ping-pong between two processes; payload %llu B "
                "(CDR), keep-last, %s\n",
                static_cast<unsigned long long>(c.payload_bytes), c.network.c_str());
  out << line;
  std::snprintf(line, sizeof(line), "machine: %s; load before: %s; profile %s, domain %d\n",
                c.machine.c_str(), c.load_before.c_str(), c.profile.c_str(), c.domain);
  out << line;
  table_header(out);
  int chain_hops = 0;
  for (const Result& r : results) {
    if (r.hops == 1) {
      table_row(out, results, r);
    } else {
      chain_hops = r.hops;
    }
  }
  out << "p50 x / p99 x: one-way figure / the bare Fast DDS probe's at the same rate and QoS.\n"
         "ddsperf prints percentiles per second: its p50/p99 are their count-weighted means.\n";
  if (chain_hops > 0) {
    std::snprintf(line, sizeof(line),
                  "\nchain (%d hops): source -> %d relay processes -> sink, source and sink in "
                  "the bench process; one-way = sink time - source stamp (steady clock)\n",
                  chain_hops, chain_hops - 1);
    out << line;
    table_header(out);
    for (const Result& r : results) {
      if (r.hops != 1) table_row(out, results, r);
    }
    out << "p50 x / p99 x: end-to-end figure / the bare Fast DDS chain's at the same rate and "
           "QoS.\n";
  }
  std::snprintf(line, sizeof(line), "load after: %s; bench took %.1f s\n", c.load_after.c_str(),
                c.duration_s);
  out << line;
  return out.str();
}

namespace {

using latency::json_distribution;
using latency::json_number;
using latency::json_string;

/// One row of "results" (one hop: with its round trips) or of "chain".
std::string json_row(const std::vector<Result>& results, const Result& r) {
  const auto [r50, r99] = ratios_to_bare(results, r);
  std::ostringstream out;
  out << "    {\"impl\": " << json_string(r.impl) << ", \"qos\": " << json_string(r.qos)
      << ", \"rate_hz\": " << json_number(r.rate_hz);
  if (r.hops != 1) out << ", \"hops\": " << r.hops;
  out << ", \"ok\": " << (r.ok ? "true" : "false") << ", \"sent\": " << r.sent
      << ", \"received\": " << r.received << ", \"note\": " << json_string(r.note)
      << ",\n     \"one_way_us\": " << json_distribution(r.one_way_us);
  if (r.hops == 1) out << ",\n     \"rtt_us\": " << json_distribution(r.rtt_us);
  out << ",\n     \"ratio_to_bare_p50\": " << json_number(r50)
      << ", \"ratio_to_bare_p99\": " << json_number(r99) << "}";
  return out.str();
}

}  // namespace

std::string to_json(const std::vector<Result>& results, const Conditions& c) {
  std::ostringstream out;
  out << "{\n  \"conditions\": {\"machine\": " << json_string(c.machine)
      << ", \"load_before\": " << json_string(c.load_before)
      << ", \"load_after\": " << json_string(c.load_after)
      << ", \"network\": " << json_string(c.network) << ", \"payload_bytes\": " << c.payload_bytes
      << ", \"domain\": " << c.domain << ", \"profile\": " << json_string(c.profile)
      << ", \"duration_s\": " << json_number(c.duration_s) << "},\n"
      << "  \"units\": \"us\",\n  \"one_way\": \"RTT / 2\",\n"
      << "  \"chain_one_way\": \"sink time - source stamp, steady clock, one process\",\n";
  for (const bool chain : {false, true}) {
    out << (chain ? ",\n  \"chain\": [" : "  \"results\": [");
    bool first = true;
    for (const Result& r : results) {
      if ((r.hops != 1) != chain) continue;
      out << (first ? "\n" : ",\n") << json_row(results, r);
      first = false;
    }
    out << (first ? "]" : "\n  ]");
  }
  out << "\n}\n";
  return out.str();
}

}  // namespace coop::coopctl::bench
