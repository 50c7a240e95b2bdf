#pragma once
// Episodes of other recorders -> our format.

#include <filesystem>
#include <string>
#include <vector>

namespace omnidp::converters {

struct ImportOptions {
  double fps = 0;             // frame rate when data.json does not say (info.image.fps); 0: 30 Hz
  std::string operator_name;  // stored in the episode
};

struct ImportResult {
  std::filesystem::path episode;  // the file written
  int64_t frames = 0;
  double fps = 0;
};

/// One xr_teleoperate episode directory (its data.json: per-frame states and actions of both
/// arms and Dex3-1 hands, no LiDAR) as one of our episodes in `out_dir`. What the source lacks
/// is marked: attribute `missing` lists it, point clouds are zeros (num_raw_points 0), legs and
/// waist read 0. Throws std::runtime_error naming data.json, the frame and the field.
ImportResult import_xr_teleoperate(const std::filesystem::path& episode_dir,
                                   const std::filesystem::path& out_dir,
                                   const ImportOptions& options = {});

}  // namespace omnidp::converters
