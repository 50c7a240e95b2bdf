#include "omnidp/lidar/prepare_frame.hpp"

#include <bit>
#include <cmath>
#include <stdexcept>

namespace omnidp::lidar {
namespace {

// xoshiro256** seeded from one draw of the caller's generator: the caller's seed still decides
// everything, at a fraction of mt19937_64's cost per number.
class FastRng {
 public:
  explicit FastRng(uint64_t seed) {
    for (uint64_t& w : s_) {  // splitmix64
      seed += 0x9E3779B97F4A7C15ull;
      uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
      w = z ^ (z >> 31);
    }
  }
  uint64_t next() {
    const uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = std::rotl(s_[3], 45);
    return result;
  }
  // Uniform integer in [0, n): multiply-shift of a 64-bit draw, bias below 2^-32 for n < 2^32.
  uint32_t below(uint32_t n) {
    return static_cast<uint32_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }

 private:
  uint64_t s_[4];
};

// Scratch buffers reused across calls on one thread.
struct Scratch {
  std::vector<uint32_t> kept;
  std::vector<uint64_t> chosen;  // bitmap over kept
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

void PrepareOptions::validate() const {
  if (!(crop_radius_m > 0) || !std::isfinite(crop_radius_m))
    throw std::invalid_argument("crop_radius_m must be a positive number");
  if (points_per_frame <= 0) throw std::invalid_argument("points_per_frame must be positive");
  for (int i = 0; i < 3; ++i)
    if (!(self_box_min[i] < self_box_max[i]))
      throw std::invalid_argument("self_box_min must be below self_box_max on every axis");
}

PreparedFrame prepare_frame(std::span<const float> xyz, const PrepareOptions& options,
                            std::mt19937_64& rng) {
  PreparedFrame out;
  prepare_frame(xyz, options, rng, out);
  return out;
}

void prepare_frame(std::span<const float> xyz, const PrepareOptions& o, std::mt19937_64& rng,
                   PreparedFrame& out) {
  const size_t n = xyz.size() / 3;
  const uint32_t want = static_cast<uint32_t>(o.points_per_frame);
  // In double, the same arithmetic the episode writer uses to check the radius.
  const double r2 = o.crop_radius_m * o.crop_radius_m;
  Scratch& s = scratch();
  s.kept.resize(n);
  uint32_t kept = 0;
  int32_t invalid = 0, self = 0;
  // Branch-free compaction (kept points are scattered through the scan, so branches mispredict).
  // The float test decides all but points within float rounding of the radius, which get the
  // exact double test the episode writer applies.
  const float r2_lo = static_cast<float>(r2 * (1.0 - 1e-5));
  const float r2_hi = static_cast<float>(r2 * (1.0 + 1e-5));
  const float* p = xyz.data();
  uint32_t* kept_index = s.kept.data();
  for (uint32_t i = 0; i < n; ++i, p += 3) {
    const float x = p[0], y = p[1], z = p[2];
    const float f2 = x * x + y * y + z * z;
    bool inside = (f2 > 0.0f) & (f2 < r2_lo);
    if (f2 >= r2_lo && f2 <= r2_hi) [[unlikely]] {
      inside = double(x) * x + double(y) * y + double(z) * z <= r2;
    }
    // f2 is NaN or infinite for any non-finite coordinate, and 0 only for the zero point.
    invalid += !(f2 > 0.0f) | (f2 > 3.0e38f);
    kept_index[kept] = i;
    kept += inside;
  }
  if (o.self_filter) {
    const auto& lo = o.self_box_min;
    const auto& hi = o.self_box_max;
    uint32_t outside_box = 0;
    for (uint32_t j = 0; j < kept; ++j) {
      const float* q = xyz.data() + static_cast<size_t>(kept_index[j]) * 3;
      const bool in_box = q[0] >= lo[0] && q[0] <= hi[0] && q[1] >= lo[1] && q[1] <= hi[1] &&
                          q[2] >= lo[2] && q[2] <= hi[2];
      kept_index[outside_box] = kept_index[j];
      outside_box += !in_box;
    }
    self = static_cast<int32_t>(kept - outside_box);
    kept = outside_box;
  }
  out.num_raw_points = static_cast<int32_t>(n);
  out.num_invalid_points = invalid;
  out.num_self_points = self;
  out.num_cropped_points = static_cast<int32_t>(kept);
  out.xyz.resize(static_cast<size_t>(want) * 3);
  float* dst = out.xyz.data();
  auto emit = [&](uint32_t input_index) {
    const float* src = xyz.data() + static_cast<size_t>(input_index) * 3;
    dst[0] = src[0];
    dst[1] = src[1];
    dst[2] = src[2];
    dst += 3;
  };

  FastRng fast(rng());
  if (kept >= want) {
    // Floyd's algorithm: exactly `want` distinct indices, each subset equally likely; the
    // bitmap then yields them in increasing order without a sort.
    s.chosen.assign((kept + 63) / 64, 0);
    for (uint32_t j = kept - want; j < kept; ++j) {
      const uint32_t t = fast.below(j + 1);
      uint64_t& word = s.chosen[t >> 6];
      const uint64_t bit = 1ull << (t & 63);
      if (word & bit)
        s.chosen[j >> 6] |= 1ull << (j & 63);
      else
        word |= bit;
    }
    for (size_t w = 0; w < s.chosen.size(); ++w)
      for (uint64_t bits = s.chosen[w]; bits; bits &= bits - 1)
        emit(s.kept[w * 64 + static_cast<uint32_t>(std::countr_zero(bits))]);
  } else if (kept > 0) {
    for (uint32_t j = 0; j < kept; ++j) emit(s.kept[j]);
    for (uint32_t j = kept; j < want; ++j) emit(s.kept[fast.below(kept)]);
  } else {
    std::fill(out.xyz.begin(), out.xyz.end(), 0.0f);
  }
}

}  // namespace omnidp::lidar
