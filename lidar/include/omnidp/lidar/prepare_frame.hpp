#pragma once
// The per-frame processing every recorded and every policy observation goes through:
// drop invalid points, crop to a radius, uniform sample to a fixed count (pure, no I/O).

#include <array>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

namespace omnidp::lidar {

struct PrepareOptions {
  double crop_radius_m = 1.3;   // drop points farther than this from the sensor origin [m]
  int points_per_frame = 4096;  // exact output count
  bool self_filter = false;     // also drop points inside self_box (the robot's own body)
  // Box around the robot's torso and arms in the LiDAR's own frame [m]. The head MID-360 is
  // mounted upside down, so the body lies along the sensor's +z. Tune it with `omnidp sim`.
  std::array<float, 3> self_box_min{-0.30f, -0.40f, 0.05f};
  std::array<float, 3> self_box_max{0.20f, 0.40f, 1.00f};
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Output of prepare_frame.
struct PreparedFrame {
  std::vector<float> xyz;          // points_per_frame × 3 [m], every norm <= crop_radius_m
  int32_t num_raw_points = 0;      // input points
  int32_t num_invalid_points = 0;  // non-finite or exactly zero (no return)
  int32_t num_self_points = 0;     // removed by the self filter
  int32_t num_cropped_points = 0;  // valid points within the radius, before sampling
};

/// Uniform sampling of exactly points_per_frame points from the valid points within the
/// radius. With at least that many, a uniformly random subset without replacement, kept in
/// input (scan) order. With fewer, all of them followed by uniform draws with replacement to
/// fill up. With none, points at the origin. Deterministic for a given `rng` state.
PreparedFrame prepare_frame(std::span<const float> xyz, const PrepareOptions& options,
                            std::mt19937_64& rng);

/// Same, writing into `out` to reuse its buffers (no allocation once warm).
void prepare_frame(std::span<const float> xyz, const PrepareOptions& options, std::mt19937_64& rng,
                   PreparedFrame& out);

}  // namespace omnidp::lidar
