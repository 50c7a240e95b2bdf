#pragma once
// SplitMix64 (Steele, Lea & Flood 2014): the same numbers for a seed on every machine, where the
// standard library's distributions are not portable. Internal to sim/tasks.

#include <cstdint>

namespace omnidp::sim::tasks::detail {

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : s_(seed) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [lo, hi), 53 random bits.
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
  bool coin() { return next() >> 63; }

 private:
  uint64_t s_;
};

}  // namespace omnidp::sim::tasks::detail
