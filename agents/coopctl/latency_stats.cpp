#include "latency_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace coop::coopctl::latency {

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) {
    return 0.0;
  }
  q = std::clamp(q, 0.0, 1.0);
  const double rank = std::ceil(q * static_cast<double>(sorted.size()));
  const std::size_t index = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

Distribution summarize(std::vector<double> values) {
  Distribution d;
  if (values.empty()) {
    return d;
  }
  std::sort(values.begin(), values.end());
  d.count = values.size();
  d.min = values.front();
  d.max = values.back();
  d.p50 = percentile(values, 0.50);
  d.p90 = percentile(values, 0.90);
  d.p99 = percentile(values, 0.99);
  double sum = 0.0;
  for (double v : values) {
    sum += v;
  }
  d.mean = sum / static_cast<double>(values.size());
  double sq = 0.0;
  for (double v : values) {
    sq += (v - d.mean) * (v - d.mean);
  }
  d.std = std::sqrt(sq / static_cast<double>(values.size()));
  return d;
}

SequenceTracker::SequenceTracker(unsigned bits, std::uint64_t reorder_window)
    : mask_(bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1),
      reorder_window_(reorder_window) {}

void SequenceTracker::add(std::uint64_t seq) {
  seq &= mask_;
  if (!started_) {
    started_ = true;
    last_ = seq;
    received_ = 1;
    return;
  }
  const std::uint64_t ahead = (seq - last_) & mask_;
  if (ahead == 0) {
    ++duplicates_;
    return;
  }
  ++received_;
  const std::uint64_t half = (mask_ >> 1) + 1;  // 2^(bits-1)
  if (ahead < half) {
    lost_ += ahead - 1;
    // Remember the newest missing numbers (older ones would be beyond the window anyway).
    const std::uint64_t keep = std::min<std::uint64_t>(ahead - 1, reorder_window_);
    for (std::uint64_t k = keep; k >= 1; --k) {
      missing_.push_back((seq - k) & mask_);
    }
    last_ = seq;
    const auto too_old = [&](std::uint64_t m) { return ((last_ - m) & mask_) > reorder_window_; };
    missing_.erase(std::remove_if(missing_.begin(), missing_.end(), too_old), missing_.end());
    return;
  }
  const auto it = std::find(missing_.begin(), missing_.end(), seq);
  if (it != missing_.end()) {
    missing_.erase(it);
    --lost_;
    ++late_;
    return;
  }
  ++restarts_;
  last_ = seq;
  missing_.clear();
}

std::vector<double> inter_arrival_us(std::vector<std::int64_t> receive_ns) {
  std::sort(receive_ns.begin(), receive_ns.end());
  std::vector<double> out;
  if (receive_ns.size() < 2) {
    return out;
  }
  out.reserve(receive_ns.size() - 1);
  for (std::size_t i = 1; i < receive_ns.size(); ++i) {
    out.push_back(static_cast<double>(receive_ns[i] - receive_ns[i - 1]) / 1e3);
  }
  return out;
}

const std::vector<std::string>& control_chain_topics() {
  static const std::vector<std::string> kChain = {
      "coop/uav/camera",       "coop/localizer/estimates", "coop/controller/status",
      "coop/uav/velocity_cmd", "coop/ugv/velocity_cmd",    "coop/sim/uav_velocity",
      "coop/sim/ugv_velocity", "coop/uav/rotor_cmd",       "coop/ugv/wheel_cmd"};
  return kChain;
}

const TopicFigures* Report::find(std::string_view topic) const {
  for (const TopicFigures& t : topics) {
    if (t.topic == topic) {
      return &t;
    }
  }
  return nullptr;
}

Collector::Collector(std::vector<std::string> topic_order) : order_(std::move(topic_order)) {}

void Collector::add(const std::string& topic, const SampleStamp& s) {
  Topic& t = topics_[topic];
  t.receive_ns[{s.sender, s.key}].push_back(s.received_ns);
  auto& writer = t.writers[s.sender];
  writer.first.add(s.seq);
  ++writer.second;
  t.hop_us.push_back(static_cast<double>(s.received_ns - s.sent_ns) / 1e3);
  if (s.origin_ns != 0) {
    const double e2e = static_cast<double>(s.received_ns - s.origin_ns) / 1e3;
    if (s.origin_sender == s.sender && s.origin_seq == s.seq) {
      t.e2e_self_us.push_back(e2e);
    } else {
      t.e2e_derived_us.push_back(e2e);
      t.age_derived_us.push_back(static_cast<double>(s.sent_ns - s.origin_ns) / 1e3);
      if (t.origins_seen.emplace(s.origin_sender, s.origin_seq, s.key).second) {
        t.e2e_first_us.push_back(e2e);
      }
      ++t.origin_senders[s.origin_sender];
      if (s.origin_sender == s.sender && s.origin_seq < s.seq) {
        ++t.stale_origin;
      }
    }
  }
  if (samples_ == 0 || s.received_ns < first_ns_) {
    first_ns_ = s.received_ns;
  }
  if (samples_ == 0 || s.received_ns > last_ns_) {
    last_ns_ = s.received_ns;
  }
  ++samples_;
}

void Collector::set_deadline_us(const std::string& topic, double deadline_us) {
  if (deadline_us > 0.0) {
    deadlines_us_[topic] = deadline_us;
  } else {
    deadlines_us_.erase(topic);
  }
}

Report Collector::report() const {
  Report r;
  r.samples = samples_;
  r.duration_s = samples_ > 0 ? static_cast<double>(last_ns_ - first_ns_) / 1e9 : 0.0;
  std::vector<std::string> names;
  for (const std::string& name : order_) {
    if (topics_.count(name) != 0 && std::find(names.begin(), names.end(), name) == names.end()) {
      names.push_back(name);
    }
  }
  for (const auto& [name, topic] : topics_) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      names.push_back(name);
    }
  }
  std::string stale;
  for (const std::string& name : names) {
    const Topic& t = topics_.at(name);
    TopicFigures f;
    f.topic = name;
    std::vector<double> intervals;
    const auto deadline = deadlines_us_.find(name);
    f.deadline_us = deadline != deadlines_us_.end() ? deadline->second : 0.0;
    double rate_sum = 0.0;
    int rated = 0;
    for (const auto& [id, times] : t.receive_ns) {
      StreamFigures sf;
      sf.sender = id.first;
      sf.key = id.second;
      sf.samples = times.size();
      const auto [lo, hi] = std::minmax_element(times.begin(), times.end());
      if (sf.samples >= 2 && *hi > *lo) {
        sf.rate_hz = static_cast<double>(sf.samples - 1) / (static_cast<double>(*hi - *lo) / 1e9);
        rate_sum += sf.rate_hz;
        ++rated;
      }
      const std::vector<double> gaps = inter_arrival_us(times);
      if (f.deadline_us > 0.0) {
        for (double g : gaps) {
          f.deadline_misses +=
              static_cast<std::uint64_t>(std::max(0.0, std::ceil(g / f.deadline_us) - 1.0));
        }
      }
      intervals.insert(intervals.end(), gaps.begin(), gaps.end());
      f.samples += sf.samples;
      f.streams.push_back(std::move(sf));
    }
    for (const auto& [sender, w] : t.writers) {
      WriterFigures wf;
      wf.sender = sender;
      wf.samples = w.second;
      wf.lost = w.first.lost();
      wf.restarts = w.first.restarts();
      wf.late = w.first.late();
      wf.duplicates = w.first.duplicates();
      f.lost += wf.lost;
      f.restarts += wf.restarts;
      f.late += wf.late;
      f.duplicates += wf.duplicates;
      f.writers.push_back(std::move(wf));
    }
    f.rate_hz = rated > 0 ? rate_sum / rated : 0.0;
    f.hop_us = summarize(t.hop_us);
    f.inter_arrival_us = summarize(std::move(intervals));
    f.jitter_us = f.inter_arrival_us.std;
    f.derived = t.e2e_derived_us.size();
    f.stale_origin = t.stale_origin;
    if (f.derived > 0) {
      f.e2e_us = summarize(t.e2e_derived_us);
      f.age_at_publication_us = summarize(t.age_derived_us);
      f.e2e_first_us = summarize(t.e2e_first_us);
      const auto top =
          std::max_element(t.origin_senders.begin(), t.origin_senders.end(),
                           [](const auto& a, const auto& b) { return a.second < b.second; });
      f.origin_sender = top->first;
    } else {
      f.e2e_us = summarize(t.e2e_self_us);
    }
    if (f.stale_origin > 0) {
      stale += (stale.empty() ? "" : ", ") + f.topic + " " + std::to_string(f.stale_origin) + "/" +
               std::to_string(f.samples);
    }
    r.topics.push_back(std::move(f));
  }
  if (!stale.empty()) {
    r.notes.push_back(
        "stale origin stamps (the sample's own writer, an older sequence number: the publisher "
        "reuses its message without clearing header.origin) on " +
        stale +
        "; end-to-end figures of these topics and of those derived from them measure the age "
        "of that old stamp, not of the data");
  }
  return r;
}

namespace {

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

std::string format_table(const Report& report) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof(line), "latency: %s (%s), %.1f s, %llu samples, %zu topics\n",
                report.source.c_str(), report.mode.c_str(), report.duration_s,
                static_cast<unsigned long long>(report.samples), report.topics.size());
  out << line;
  std::snprintf(line, sizeof(line), "%-26s %8s %4s %7s %6s | %-31s | %8s | %s\n", "", "", "", "",
                "", "hop latency, us", "jitter", "end to end, ms");
  out << line;
  std::snprintf(line, sizeof(line), "%-26s %8s %4s %7s %6s | %7s %7s %7s %7s | %8s | %7s %7s %7s\n",
                "topic", "samples", "strm", "rate_hz", "lost", "p50", "p90", "p99", "max", "std us",
                "p50", "p99", "max");
  out << line;
  for (const TopicFigures& t : report.topics) {
    const bool e2e = t.derived > 0;
    std::snprintf(line, sizeof(line),
                  "%-26s %8llu %4zu %7.1f %6llu | %7.0f %7.0f %7.0f %7.0f | %8.0f | %7s %7s %7s\n",
                  t.topic.c_str(), static_cast<unsigned long long>(t.samples), t.streams.size(),
                  t.rate_hz, static_cast<unsigned long long>(t.lost), t.hop_us.p50, t.hop_us.p90,
                  t.hop_us.p99, t.hop_us.max, t.jitter_us,
                  e2e ? fmt("%.2f", t.e2e_us.p50 / 1e3).c_str() : "-",
                  e2e ? fmt("%.2f", t.e2e_us.p99 / 1e3).c_str() : "-",
                  e2e ? fmt("%.2f", t.e2e_us.max / 1e3).c_str() : "-");
    out << line;
  }
  out << "hop = receive time - header.wall_time_ns; jitter = std of the inter-arrival intervals "
         "per (sender, key);\nlost = sequence-number gaps per writer (sender); end to end = "
         "receive "
         "time - header.origin.wall_time_ns.\n";
  bool any_chain = false;
  int step = 0;
  for (const std::string& name : control_chain_topics()) {
    const TopicFigures* t = report.find(name);
    if (t == nullptr) {
      continue;
    }
    if (!any_chain) {
      any_chain = true;
      out << "\ncontrol chain (end to end from the camera sample it derives from, ms):\n";
      std::snprintf(line, sizeof(line), "  %-4s %-26s %-12s %13s | %9s | %7s %7s %7s %7s\n", "step",
                    "topic", "origin from", "derived", "age at pub", "p50", "p90", "p99", "max");
      out << line;
    }
    ++step;
    const std::string derived = std::to_string(t->derived) + "/" + std::to_string(t->samples);
    std::snprintf(line, sizeof(line), "  %-4d %-26s %-12s %13s | %9.2f | %7.2f %7.2f %7.2f %7.2f\n",
                  step, t->topic.c_str(), t->derived > 0 ? t->origin_sender.c_str() : "(itself)",
                  derived.c_str(), t->age_at_publication_us.p50 / 1e3, t->e2e_us.p50 / 1e3,
                  t->e2e_us.p90 / 1e3, t->e2e_us.p99 / 1e3, t->e2e_us.max / 1e3);
    out << line;
  }
  if (any_chain) {
    out << "  age at pub = header.wall_time_ns - origin (p50): time spent upstream before this "
           "hop;\n  samples that are their own origin (sensor data, stale commands) are left "
           "out of a derived topic's figures.\n";
  }
  for (const std::string& note : report.notes) {
    out << "note: " << note << '\n';
  }
  return out.str();
}

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) {
    return "null";
  }
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

std::string json_distribution(const Distribution& d) {
  return "{\"count\": " + std::to_string(d.count) + ", \"min\": " + json_number(d.min) +
         ", \"p50\": " + json_number(d.p50) + ", \"p90\": " + json_number(d.p90) +
         ", \"p99\": " + json_number(d.p99) + ", \"max\": " + json_number(d.max) +
         ", \"mean\": " + json_number(d.mean) + ", \"std\": " + json_number(d.std) + "}";
}

std::string to_json(const Report& report) {
  std::ostringstream out;
  out << "{\n  \"source\": " << json_string(report.source)
      << ",\n  \"mode\": " << json_string(report.mode)
      << ",\n  \"duration_s\": " << json_number(report.duration_s)
      << ",\n  \"samples\": " << report.samples
      << ",\n  \"units\": \"us\",\n  \"percentiles\": \"nearest rank\","
      << "\n  \"jitter\": \"standard deviation of the inter-arrival intervals of each (sender, "
         "key) stream, pooled per topic\",\n  \"topics\": [";
  bool first = true;
  for (const TopicFigures& t : report.topics) {
    out << (first ? "\n" : ",\n") << "    {\"topic\": " << json_string(t.topic)
        << ", \"samples\": " << t.samples << ", \"lost\": " << t.lost << ", \"loss_ratio\": "
        << json_number(t.samples + t.lost > 0
                           ? static_cast<double>(t.lost) / static_cast<double>(t.samples + t.lost)
                           : 0.0)
        << ", \"restarts\": " << t.restarts << ", \"late\": " << t.late
        << ", \"duplicates\": " << t.duplicates << ", \"rate_hz\": " << json_number(t.rate_hz)
        << ", \"deadline_us\": " << json_number(t.deadline_us)
        << ", \"deadline_misses\": " << t.deadline_misses
        << ",\n     \"hop_us\": " << json_distribution(t.hop_us)
        << ",\n     \"inter_arrival_us\": " << json_distribution(t.inter_arrival_us)
        << ",\n     \"jitter_us\": " << json_number(t.jitter_us)
        << ",\n     \"e2e_us\": " << json_distribution(t.e2e_us)
        << ",\n     \"age_at_publication_us\": " << json_distribution(t.age_at_publication_us)
        << ",\n     \"derived\": " << t.derived << ", \"stale_origin\": " << t.stale_origin
        << ", \"origin_sender\": " << json_string(t.origin_sender) << ",\n     \"streams\": [";
    bool first_stream = true;
    for (const StreamFigures& s : t.streams) {
      out << (first_stream ? "" : ", ") << "{\"sender\": " << json_string(s.sender)
          << ", \"key\": " << json_string(s.key) << ", \"samples\": " << s.samples
          << ", \"rate_hz\": " << json_number(s.rate_hz) << "}";
      first_stream = false;
    }
    out << "],\n     \"writers\": [";
    bool first_writer = true;
    for (const WriterFigures& w : t.writers) {
      out << (first_writer ? "" : ", ") << "{\"sender\": " << json_string(w.sender)
          << ", \"samples\": " << w.samples << ", \"lost\": " << w.lost
          << ", \"restarts\": " << w.restarts << ", \"late\": " << w.late
          << ", \"duplicates\": " << w.duplicates << "}";
      first_writer = false;
    }
    out << "]}";
    first = false;
  }
  out << "\n  ],\n  \"chain\": [";
  first = true;
  int step = 0;
  for (const std::string& name : control_chain_topics()) {
    const TopicFigures* t = report.find(name);
    if (t == nullptr) {
      continue;
    }
    out << (first ? "\n" : ",\n") << "    {\"step\": " << ++step
        << ", \"topic\": " << json_string(t->topic) << ", \"derived\": " << t->derived
        << ", \"samples\": " << t->samples
        << ", \"origin_sender\": " << json_string(t->origin_sender)
        << ",\n     \"e2e_us\": " << json_distribution(t->e2e_us)
        << ",\n     \"age_at_publication_us\": " << json_distribution(t->age_at_publication_us)
        << ",\n     \"e2e_first_us\": " << json_distribution(t->e2e_first_us) << "}";
    first = false;
  }
  out << "\n  ],\n  \"notes\": [";
  first = true;
  for (const std::string& note : report.notes) {
    out << (first ? "" : ", ") << json_string(note);
    first = false;
  }
  out << "]\n}\n";
  return out.str();
}

}  // namespace coop::coopctl::latency
