#pragma once
// Pure index arithmetic that maps raw streams onto LiDAR frame times (no I/O).

#include <cstdint>
#include <span>
#include <vector>

namespace omnidp::dataset {

/// Linear interpolation weights of one frame: value = (1 - w) * row[i0] + w * row[i1].
struct InterpolationBracket {
  int64_t i0 = -1;  // -1 when the stream is empty
  int64_t i1 = -1;
  double w = 0.0;   // in [0, 1]
};

/// For each frame time, the bracketing samples of a stream with non-decreasing times.
/// Frames before the first sample hold the first sample, after the last hold the last one.
std::vector<InterpolationBracket> interpolation_brackets(std::span<const int64_t> sample_t_ns,
                                                         std::span<const int64_t> frame_t_ns);

/// For each frame time, the index of the latest sample at or before it; -1 if there is none.
std::vector<int64_t> latest_at_or_before(std::span<const int64_t> sample_t_ns,
                                         std::span<const int64_t> frame_t_ns);

}  // namespace omnidp::dataset
