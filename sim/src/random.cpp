#include "coop/sim/random.hpp"

#include <cmath>

namespace coop::sim {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

constexpr double kTwoPi = 6.283185307179586476925286766559;

}  // namespace

std::uint64_t derive_seed(std::uint64_t scenario_seed, StreamKind kind, std::uint32_t robot_id) {
  const std::uint64_t key = (static_cast<std::uint64_t>(kind) << 32) | robot_id;
  return splitmix64(splitmix64(scenario_seed) ^ splitmix64(key));
}

double RandomStream::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double RandomStream::normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
  const double u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  cached_normal_ = radius * std::sin(kTwoPi * u2);
  has_cached_normal_ = true;
  return radius * std::cos(kTwoPi * u2);
}

std::uint64_t RandomStream::below(std::uint64_t n) {
  const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
  return k < n ? k : n - 1;
}

std::uint32_t RandomStream::poisson(double mean, std::uint32_t cap) {
  if (!(mean > 0.0)) {
    return 0;
  }
  const double limit = std::exp(-mean);
  double product = uniform();
  std::uint32_t count = 0;
  while (product > limit && count < cap) {
    ++count;
    product *= uniform();
  }
  return count;
}

}  // namespace coop::sim
