/// @file
/// Reproducible random streams. std::mt19937_64 has an output sequence fixed by the C++
/// standard; the standard distributions do not, so the uniform, normal (Box-Muller), Poisson and
/// shuffle transforms are our own. Given the same libm, a stream yields the same numbers with
/// any standard library.
#pragma once

#include <cstdint>
#include <random>

namespace coop::sim {

/// Kinds of random stream; with the robot id they key the seed of each stream.
enum class StreamKind : std::uint64_t {
  kWind = 1,
  kImu = 2,
  kAltimeter = 3,
  kVelocity = 4,
  kCamera = 5,
  kEncoders = 6,
  kLaser = 7,
};

/// Seed of one stream, derived from the scenario seed by splitmix64 over (kind, robot_id), so
/// that adding a sensor or a robot leaves every other stream unchanged.
std::uint64_t derive_seed(std::uint64_t scenario_seed, StreamKind kind, std::uint32_t robot_id = 0);

/// One seeded random stream.
class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed = 0) : engine_(seed) {}

  /// Uniform in [0, 1), 53 random bits.
  double uniform();
  /// Standard normal N(0, 1), Box-Muller; the second value of each pair is kept for the next
  /// call.
  double normal();
  /// Uniform integer in [0, n); n > 0.
  std::uint64_t below(std::uint64_t n);
  /// Poisson count with the given mean (Knuth's product method), capped at `cap`.
  std::uint32_t poisson(double mean, std::uint32_t cap);
  /// True with probability p.
  bool bernoulli(double p) { return uniform() < p; }
  /// Raw engine output (for tests of the standard sequence).
  std::uint64_t raw() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  double cached_normal_ = 0.0;
  bool has_cached_normal_ = false;
};

}  // namespace coop::sim
