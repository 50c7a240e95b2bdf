#pragma once
// What `omnidp info` reports about an episode.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "omnidp/dataset/episode_reader.hpp"

namespace omnidp::dataset {

/// Timing of one stream.
struct StreamStats {
  std::string name;  // "frames", "proprio", "command", "teleop"
  int64_t count = 0;
  double duration_s = 0;  // last - first sample
  double rate_hz = 0;     // (count - 1) / duration
  double max_gap_s = 0;   // largest interval between samples
  int64_t gaps = 0;       // intervals longer than twice the median interval
};

/// Timing statistics of sorted sample times (pure function).
StreamStats stream_stats(const std::string& name, std::span<const int64_t> t_ns);

struct JointRange {
  std::string name;
  double min = 0, max = 0;  // [rad]; NaN when the stream is empty
};

struct EpisodeSummary {
  std::string file;
  EpisodeAttributes attributes;
  int64_t num_frames = 0;
  double duration_s = 0;  // end_time_ns - start_time_ns
  std::vector<StreamStats> streams;
  std::vector<JointRange> joints;  // from /raw/proprio/q
  uint64_t file_bytes = 0;
  uint64_t logical_bytes = 0;  // all datasets, uncompressed
  uint64_t stored_bytes = 0;   // all datasets, as stored
  uint64_t point_cloud_logical_bytes = 0;
  uint64_t point_cloud_stored_bytes = 0;
};

/// Reads what the summary needs, streaming /raw/proprio/q in blocks.
EpisodeSummary summarize_episode(const EpisodeReader& reader);

}  // namespace omnidp::dataset
