#pragma once
// Pure index arithmetic that maps raw streams onto LiDAR frame times (no I/O).

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace omnidp::dataset {

/// Linear interpolation weights of one frame: value = (1 - w) * row[i0] + w * row[i1].
struct InterpolationBracket {
  int64_t i0 = -1;  // -1 when the frame has no value: the stream is empty, or silent around it
  int64_t i1 = -1;
  double w = 0.0;  // in [0, 1]
};

/// For each frame time, the bracketing samples of a stream with non-decreasing times.
/// Frames before the first sample hold the first sample, after the last hold the last one.
/// With max_gap_ns, a frame gets no bracket (i0 = i1 = -1) when its two bracketing samples are
/// more than max_gap_ns apart (the stream fell silent around it), or when it lies more than
/// max_gap_ns before the first or after the last sample: nothing is interpolated across a gap
/// (a frame exactly on a sample keeps that sample).
std::vector<InterpolationBracket> interpolation_brackets(
    std::span<const int64_t> sample_t_ns, std::span<const int64_t> frame_t_ns,
    int64_t max_gap_ns = std::numeric_limits<int64_t>::max());

/// For each frame time, the index of the latest sample at or before it; -1 if there is none.
std::vector<int64_t> latest_at_or_before(std::span<const int64_t> sample_t_ns,
                                         std::span<const int64_t> frame_t_ns);

}  // namespace omnidp::dataset
