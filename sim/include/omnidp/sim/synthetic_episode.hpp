#pragma once
// A deterministic synthetic recording (table scene seen by a head LiDAR, moving arms) for the
// demo, benchmarks and tests, until the MuJoCo simulator feeds the recorder. Frames go through
// the same lidar::prepare_frame as recorded data.

#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/samples.hpp"

namespace omnidp::sim {

using dataset::JointVector;

struct SyntheticEpisodeOptions {
  double duration_s = 10.0;        // episode length [s]
  double frame_rate_hz = 10.0;     // LiDAR frames [Hz]
  double proprio_rate_hz = 500.0;  // rt/lowstate rate [Hz]
  double command_rate_hz = 50.0;   // teleop command rate [Hz]; 0: no commands, no teleop
  int rays_per_frame = 20000;      // raw points per frame before the crop
  double range_noise_m = 0.02;     // 1-sigma range noise [m]
  int points_per_frame = dataset::kDefaultPointsPerFrame;
  double crop_radius_m = dataset::kDefaultCropRadiusM;
  uint64_t seed = 1;
  int64_t start_time_ns = 1'765'000'000'000'000'000;  // UNIX ns of the first sample
};

/// Ray-casts one raw scan (rays_per_frame points, sensor frame, scan order; rays without a
/// return are zero points) of a pattern that shifts every frame, against a table with boxes and
/// cups, a shelf and the floor.
std::vector<float> synthetic_scan(int64_t frame_index, const SyntheticEpisodeOptions& options,
                                  std::mt19937_64& rng);

/// synthetic_scan followed by lidar::prepare_frame with the options' radius and point count.
struct SyntheticFrame {
  std::vector<float> xyz;  // points_per_frame × 3 [m]
  int32_t num_raw_points = 0;
  int32_t num_cropped_points = 0;
};
SyntheticFrame synthetic_frame(int64_t frame_index, const SyntheticEpisodeOptions& options,
                               std::mt19937_64& rng);

/// Smooth in-range joint motion at time t [s] (episode joint order).
JointVector synthetic_joint_positions(double t_s);

/// Appends the whole synthetic recording to `writer` in time order. `progress(done, total)` is
/// called once per frame when given.
void write_synthetic_episode(dataset::EpisodeWriter& writer, const SyntheticEpisodeOptions& options,
                             const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace omnidp::sim
