#include "coop/runtime/chain_latency.hpp"

namespace coop::runtime {

bool ChainLatency::add(std::uint32_t robot_id, std::uint64_t origin_seq,
                       std::int64_t origin_wall_ns, std::int64_t received_ns) {
  const auto [it, first] = last_origin_.try_emplace(robot_id, origin_seq);
  if (!first && it->second == origin_seq) {
    return false;  // a re-send acting on the same frame
  }
  it->second = origin_seq;
  const double us = static_cast<double>(received_ns - origin_wall_ns) * 1e-3;
  if (!(us >= 0.0 && us < 60e6)) {
    return false;  // clocks of another host, or a stamp that is no stamp
  }
  ++counted_;
  window_.push_back(us);
  if (retained_.size() < max_retained_) {
    retained_.push_back(us);
  } else {
    // Reservoir sampling (xorshift64): each of the counted samples is kept with equal chance.
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 7;
    rng_ ^= rng_ << 17;
    const std::uint64_t slot = rng_ % counted_;
    if (slot < max_retained_) {
      retained_[slot] = us;
    }
  }
  return true;
}

LatencySummary ChainLatency::take_window() {
  LatencySummary s = summarize_latency_us(window_);
  window_.clear();
  return s;
}

}  // namespace coop::runtime
