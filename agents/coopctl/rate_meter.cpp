#include <algorithm>
#include <cmath>

#include "topic_tools.hpp"

namespace coop::coopctl {

void RateMeter::add(std::int64_t now_ns, std::uint64_t seq) {
  ++total_;
  if (seq > 0 && last_seq_ > 0) {
    if (seq > last_seq_ + 1) {
      seq_gaps_ += seq - last_seq_ - 1;
    }
    // seq <= last_seq_: a restarted writer counts from 1 again (or a duplicate); no gap.
  }
  if (seq > 0) {
    last_seq_ = seq;
  }
  if (window_start_ns_ < 0) {
    window_start_ns_ = now_ns;
  }
  if (last_ns_ >= 0) {
    const double gap = static_cast<double>(now_ns - last_ns_) * 1e-9;
    if (n_ == 0) {
      min_ = max_ = gap;
    } else {
      min_ = std::min(min_, gap);
      max_ = std::max(max_, gap);
    }
    ++n_;
    sum_ += gap;
    sum2_ += gap * gap;
  }
  last_ns_ = now_ns;
  window_last_ns_ = now_ns;
}

RateMeter::Figures RateMeter::window() {
  Figures f;
  f.samples = n_;
  f.seq_gaps = seq_gaps_;
  if (n_ > 0) {
    const double mean = sum_ / static_cast<double>(n_);
    f.rate_hz = mean > 0.0 ? 1.0 / mean : 0.0;
    f.min_gap_s = min_;
    f.max_gap_s = max_;
    f.std_gap_s = std::sqrt(std::max(0.0, sum2_ / static_cast<double>(n_) - mean * mean));
  }
  n_ = 0;
  sum_ = sum2_ = 0.0;
  window_start_ns_ = window_last_ns_;
  return f;
}

}  // namespace coop::coopctl
