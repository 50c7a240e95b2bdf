#include "omnidp/lidar/prepare_frame.hpp"

#include <bit>
#include <cmath>
#include <stdexcept>

namespace omnidp::lidar {
namespace {

// Uniform integer in [0, n) from one 64-bit draw (multiply-shift; bias below 2^-32 for n < 2^32).
inline uint32_t below(std::mt19937_64& rng, uint32_t n) {
  return static_cast<uint32_t>((static_cast<unsigned __int128>(rng()) * n) >> 64);
}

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
  const float* p = xyz.data();
  for (uint32_t i = 0; i < n; ++i, p += 3) {
    const float x = p[0], y = p[1], z = p[2];
    const double d2 = double(x) * x + double(y) * y + double(z) * z;
    // Non-finite coordinates make d2 NaN or inf: neither passes `d2 <= r2`.
    if (!(d2 <= r2)) {
      if (!std::isfinite(d2)) ++invalid;
      continue;
    }
    if (d2 == 0.0) {
      ++invalid;
      continue;
    }
    if (o.self_filter && x >= o.self_box_min[0] && x <= o.self_box_max[0] &&
        y >= o.self_box_min[1] && y <= o.self_box_max[1] && z >= o.self_box_min[2] &&
        z <= o.self_box_max[2]) {
      ++self;
      continue;
    }
    s.kept[kept++] = i;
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

  if (kept >= want) {
    // Floyd's algorithm: exactly `want` distinct indices, each subset equally likely; the
    // bitmap then yields them in increasing order without a sort.
    s.chosen.assign((kept + 63) / 64, 0);
    for (uint32_t j = kept - want; j < kept; ++j) {
      const uint32_t t = below(rng, j + 1);
      uint64_t& word = s.chosen[t >> 6];
      const uint64_t bit = 1ull << (t & 63);
      if (word & bit) s.chosen[j >> 6] |= 1ull << (j & 63);
      else word |= bit;
    }
    for (size_t w = 0; w < s.chosen.size(); ++w)
      for (uint64_t bits = s.chosen[w]; bits; bits &= bits - 1)
        emit(s.kept[w * 64 + static_cast<uint32_t>(std::countr_zero(bits))]);
  } else if (kept > 0) {
    for (uint32_t j = 0; j < kept; ++j) emit(s.kept[j]);
    for (uint32_t j = kept; j < want; ++j) emit(s.kept[below(rng, kept)]);
  } else {
    std::fill(out.xyz.begin(), out.xyz.end(), 0.0f);
  }
}

}  // namespace omnidp::lidar
