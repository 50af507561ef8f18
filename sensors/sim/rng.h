// A seeded random generator whose sequences are the same on every platform and standard
// library (std:: distributions are not specified bit-exactly): SplitMix64 with our own
// uniform and normal draws. The simulator uses it so a seed names one world, one flight.
#pragma once

#include <cmath>
#include <cstdint>

namespace skyfix::sim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed ^ 0x9E3779B97F4A7C15ull) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }  // [lo, hi]
  double normal() {  // Box–Muller, one value per call
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * M_PI * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  // An independent generator for a named purpose (same seed, different stream).
  Rng fork(std::uint64_t salt) const { return Rng(s_ * 0xD1342543DE82EF95ull + salt); }

 private:
  std::uint64_t s_;
};

}  // namespace skyfix::sim
