#pragma once

#include <cstdint>
#include <string_view>

namespace horti {

// A seeded pseudo-random generator whose output is identical on every platform and standard library
// (std::uniform_real_distribution is not: its algorithm is implementation-defined). SplitMix64
// core. Not thread-safe; pass one per consumer. Never seeded from the clock.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}

  // Derives an independent stream, e.g. Rng::Derive(scene_seed, "plant/17").
  static Rng Derive(uint64_t seed, std::string_view label);

  uint64_t NextU64();
  // Uniform in [0, 1).
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  // Uniform integer in [lo, hi] (inclusive).
  int UniformInt(int lo, int hi);
  // Normal(0, 1) by Box-Muller (deterministic, no cached second value).
  double Normal();
  bool Bernoulli(double p) { return Uniform() < p; }

 private:
  uint64_t state_;
};

// FNV-1a 64-bit hash of a string; stable across platforms and runs.
uint64_t StableHash(std::string_view text);

}  // namespace horti
