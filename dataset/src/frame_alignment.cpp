#include "omnidp/dataset/frame_alignment.hpp"

#include <algorithm>

namespace omnidp::dataset {

std::vector<InterpolationBracket> interpolation_brackets(std::span<const int64_t> sample_t_ns,
                                                         std::span<const int64_t> frame_t_ns) {
  std::vector<InterpolationBracket> out(frame_t_ns.size());
  const auto n = static_cast<int64_t>(sample_t_ns.size());
  if (n == 0) return out;
  for (size_t k = 0; k < frame_t_ns.size(); ++k) {
    const int64_t t = frame_t_ns[k];
    // First sample strictly after t; its predecessor is at or before t.
    const auto it = std::upper_bound(sample_t_ns.begin(), sample_t_ns.end(), t);
    const int64_t hi = it - sample_t_ns.begin();
    InterpolationBracket b;
    if (hi == 0) {
      b = {0, 0, 0.0};
    } else if (hi == n) {
      b = {n - 1, n - 1, 0.0};
    } else {
      const int64_t lo = hi - 1;
      const double span = static_cast<double>(sample_t_ns[hi] - sample_t_ns[lo]);
      const double w = span > 0 ? static_cast<double>(t - sample_t_ns[lo]) / span : 0.0;
      b = {lo, hi, std::clamp(w, 0.0, 1.0)};
    }
    out[k] = b;
  }
  return out;
}

std::vector<int64_t> latest_at_or_before(std::span<const int64_t> sample_t_ns,
                                         std::span<const int64_t> frame_t_ns) {
  std::vector<int64_t> out(frame_t_ns.size(), -1);
  for (size_t k = 0; k < frame_t_ns.size(); ++k) {
    const auto it = std::upper_bound(sample_t_ns.begin(), sample_t_ns.end(), frame_t_ns[k]);
    out[k] = (it - sample_t_ns.begin()) - 1;
  }
  return out;
}

}  // namespace omnidp::dataset
