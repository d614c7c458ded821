// A seeded generator whose draws are identical on every platform and standard library
// (std::normal_distribution is not specified bit-for-bit), so same seed, same outputs.
#pragma once

#include <cstdint>

namespace offsite {

class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed ^ 0x9E3779B97F4A7C15ULL) { Next(); }
  uint64_t Next();                    // splitmix64
  double Uniform();                   // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int UniformInt(int lo, int hi);     // [lo, hi]
  double Normal(double mean = 0.0, double stddev = 1.0);  // Box-Muller

  // A stream derived from this seed and a key, independent of draw order elsewhere.
  static uint64_t Derive(uint64_t seed, uint64_t key);

 private:
  uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace offsite
