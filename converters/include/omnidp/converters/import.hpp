#pragma once
// Episodes of other recorders -> our format.

#include <filesystem>
#include <string>
#include <vector>

namespace omnidp::converters {

struct ImportOptions {
  // Frame rate [Hz] used only where data.json gives none (info.image.fps); 0: none given, and
  // then a data.json without info.image.fps is refused (the rate is never guessed).
  double fps = 0;
  std::string operator_name;  // stored in the episode
};

struct ImportResult {
  std::filesystem::path episode;  // the file written
  int64_t frames = 0;
  double fps = 0;                     // the rate the frames were placed at [Hz]
  std::vector<std::string> warnings;  // e.g. an --fps that data.json overrode
};

/// One xr_teleoperate episode directory (its data.json: per-frame states and actions of both
/// arms and Dex3-1 hands, no LiDAR) as one of our episodes in `out_dir`. What the source lacks
/// is marked: attribute `missing` lists it, point clouds are zeros (num_raw_points 0), legs and
/// waist read 0. Throws std::runtime_error naming data.json, the frame and the field.
ImportResult import_xr_teleoperate(const std::filesystem::path& episode_dir,
                                   const std::filesystem::path& out_dir,
                                   const ImportOptions& options = {});

}  // namespace omnidp::converters
