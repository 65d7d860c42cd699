#include "bench_stats.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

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

const Result* find_result(const std::vector<Result>& results, const std::string& impl,
                          const std::string& qos, double rate_hz) {
  for (const Result& r : results) {
    if (r.impl == impl && r.qos == qos && r.rate_hz == rate_hz && r.ok) {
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
  std::snprintf(line, sizeof(line), "%-8s %-11s %-19s %8s %6s | %8s %8s %8s | %6s %6s\n", "rate",
                "qos", "implementation", "samples", "lost", "p50 us", "p99 us", "max us", "p50 x",
                "p99 x");
  out << line;
  for (const Result& r : results) {
    const std::string rate = std::to_string(static_cast<int>(r.rate_hz)) + " Hz";
    const std::string qos = r.qos == "best_effort" ? "best effort" : r.qos;
    if (!r.ok) {
      std::snprintf(line, sizeof(line), "%-8s %-11s %-19s   not measured: %s\n", rate.c_str(),
                    qos.c_str(), impl_label(r.impl), r.note.c_str());
      out << line;
      continue;
    }
    const Result* bare = find_result(results, "fastdds_bare", r.qos, r.rate_hz);
    const double r50 = bare != nullptr ? ratio(r.one_way_us.p50, bare->one_way_us.p50) : NAN;
    const double r99 = bare != nullptr ? ratio(r.one_way_us.p99, bare->one_way_us.p99) : NAN;
    const std::uint64_t lost = r.sent > r.received ? r.sent - r.received : 0;
    std::snprintf(line, sizeof(line),
                  "%-8s %-11s %-19s %8llu %6llu | %8.1f %8.1f %8.1f | %6s %6s\n", rate.c_str(),
                  qos.c_str(), impl_label(r.impl), static_cast<unsigned long long>(r.received),
                  static_cast<unsigned long long>(lost), r.one_way_us.p50, r.one_way_us.p99,
                  r.one_way_us.max, r.impl == "fastdds_bare" ? "1" : ratio_text(r50).c_str(),
                  r.impl == "fastdds_bare" ? "1" : ratio_text(r99).c_str());
    out << line;
  }
  out << "p50 x / p99 x: one-way figure / the bare Fast DDS probe's at the same rate and QoS.\n"
         "ddsperf prints percentiles per second: its p50/p99 are their count-weighted means.\n";
  std::snprintf(line, sizeof(line), "load after: %s; bench took %.1f s\n", c.load_after.c_str(),
                c.duration_s);
  out << line;
  return out.str();
}

namespace {

using latency::json_distribution;

}  // namespace

std::string to_json(const std::vector<Result>& results, const Conditions& c) {
  using latency::json_number;
  using latency::json_string;
  std::ostringstream out;
  out << "{\n  \"conditions\": {\"machine\": " << json_string(c.machine)
      << ", \"load_before\": " << json_string(c.load_before)
      << ", \"load_after\": " << json_string(c.load_after)
      << ", \"network\": " << json_string(c.network) << ", \"payload_bytes\": " << c.payload_bytes
      << ", \"domain\": " << c.domain << ", \"profile\": " << json_string(c.profile)
      << ", \"duration_s\": " << json_number(c.duration_s) << "},\n"
      << "  \"units\": \"us\",\n  \"one_way\": \"RTT / 2\",\n  \"results\": [";
  bool first = true;
  for (const Result& r : results) {
    const Result* bare = find_result(results, "fastdds_bare", r.qos, r.rate_hz);
    const double r50 = bare != nullptr ? ratio(r.one_way_us.p50, bare->one_way_us.p50) : NAN;
    const double r99 = bare != nullptr ? ratio(r.one_way_us.p99, bare->one_way_us.p99) : NAN;
    out << (first ? "\n" : ",\n") << "    {\"impl\": " << json_string(r.impl)
        << ", \"qos\": " << json_string(r.qos) << ", \"rate_hz\": " << json_number(r.rate_hz)
        << ", \"ok\": " << (r.ok ? "true" : "false") << ", \"sent\": " << r.sent
        << ", \"received\": " << r.received << ", \"note\": " << json_string(r.note)
        << ",\n     \"one_way_us\": " << json_distribution(r.one_way_us)
        << ",\n     \"rtt_us\": " << json_distribution(r.rtt_us)
        << ",\n     \"ratio_to_bare_p50\": " << json_number(r.ok ? r50 : NAN)
        << ", \"ratio_to_bare_p99\": " << json_number(r.ok ? r99 : NAN) << "}";
    first = false;
  }
  out << "\n  ]\n}\n";
  return out.str();
}

}  // namespace coop::coopctl::bench
