#include "coop/runtime/stream_stats.hpp"

#include <algorithm>
#include <cmath>

namespace coop::runtime {
namespace {
constexpr std::size_t kMaxRetained = 1'000'000;

double percentile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * frac;
}
}  // namespace

void StreamStats::add(std::uint64_t seq, std::int64_t sent_ns, std::int64_t received_ns) {
  ++received_;
  if (received_ == 1) {
    first_seq_ = seq;
    max_seq_ = seq;
  } else if (seq > max_seq_) {
    max_seq_ = seq;
  } else {
    first_seq_ = std::min(first_seq_, seq);
    ++out_of_order_;
  }
  const double latency_us = static_cast<double>(received_ns - sent_ns) * 1e-3;
  window_.push_back(latency_us);
  if (all_.size() < kMaxRetained) {
    all_.push_back(latency_us);
  }
}

std::uint64_t StreamStats::lost() const {
  if (received_ == 0) {
    return 0;
  }
  const std::uint64_t span = max_seq_ - first_seq_ + 1;
  return span > received_ ? span - received_ : 0;
}

LatencySummary StreamStats::window_latency() const { return summarize_latency_us(window_); }
LatencySummary StreamStats::total_latency() const { return summarize_latency_us(all_); }

LatencySummary summarize_latency_us(std::vector<double> samples_us) {
  LatencySummary s;
  if (samples_us.empty()) {
    return s;
  }
  std::sort(samples_us.begin(), samples_us.end());
  s.count = samples_us.size();
  s.p50_us = percentile(samples_us, 0.50);
  s.p90_us = percentile(samples_us, 0.90);
  s.p99_us = percentile(samples_us, 0.99);
  s.max_us = samples_us.back();
  double sum = 0.0;
  for (double v : samples_us) {
    sum += v;
  }
  s.mean_us = sum / static_cast<double>(s.count);
  double var = 0.0;
  for (double v : samples_us) {
    var += (v - s.mean_us) * (v - s.mean_us);
  }
  s.jitter_us = std::sqrt(var / static_cast<double>(s.count));
  return s;
}

}  // namespace coop::runtime
