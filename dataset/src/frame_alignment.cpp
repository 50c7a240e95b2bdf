#include "omnidp/dataset/frame_alignment.hpp"

#include <algorithm>
#include <limits>

namespace omnidp::dataset {

std::vector<InterpolationBracket> interpolation_brackets(std::span<const int64_t> sample_t_ns,
                                                         std::span<const int64_t> frame_t_ns,
                                                         int64_t max_gap_ns) {
  std::vector<InterpolationBracket> out(frame_t_ns.size());
  const auto n = static_cast<int64_t>(sample_t_ns.size());
  if (n == 0) return out;
  for (size_t k = 0; k < frame_t_ns.size(); ++k) {
    const int64_t t = frame_t_ns[k];
    // First sample strictly after t; its predecessor is at or before t.
    const auto it = std::upper_bound(sample_t_ns.begin(), sample_t_ns.end(), t);
    const int64_t hi = it - sample_t_ns.begin();
    InterpolationBracket b;
    // Differences as unsigned: times far apart (or a bound near INT64_MAX) never overflow.
    auto within = [max_gap_ns](int64_t from, int64_t to) {
      return max_gap_ns == std::numeric_limits<int64_t>::max() ||
             static_cast<uint64_t>(to) - static_cast<uint64_t>(from) <=
                 static_cast<uint64_t>(max_gap_ns);
    };
    if (hi == 0) {
      if (within(t, sample_t_ns[0])) b = {0, 0, 0.0};
    } else if (hi == n) {
      if (within(sample_t_ns[n - 1], t)) b = {n - 1, n - 1, 0.0};
    } else if (within(sample_t_ns[hi - 1], sample_t_ns[hi])) {
      const int64_t lo = hi - 1;
      // Non-decreasing times: the unsigned differences are exact, also for times far apart.
      auto after = [](int64_t from, int64_t to) {
        return static_cast<double>(static_cast<uint64_t>(to) - static_cast<uint64_t>(from));
      };
      const double span = after(sample_t_ns[lo], sample_t_ns[hi]);
      const double w = span > 0 ? after(sample_t_ns[lo], t) / span : 0.0;
      b = {lo, hi, std::clamp(w, 0.0, 1.0)};
    } else if (sample_t_ns[hi - 1] == t) {
      b = {hi - 1, hi - 1, 0.0};  // exactly on the sample before a silence: measured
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
