#pragma once
// A one-glance picture of an episode: a title (file, task, label, frames, duration), a top view
// of one LiDAR frame in the robot's axes (the G1's MID-360 is inverted; colour = height relative to
// the LiDAR, with its legend, scale bar and crop circle)
// and the arm joint trajectories (measured solid, targets light; time and angle axes, a legend
// of the joints) with that frame's time marked.

#include <cstdint>
#include <filesystem>

#include "omnidp/validation/image.hpp"

namespace omnidp::validation {

struct PreviewOptions {
  int64_t frame = -1;  // which LiDAR frame; -1: the middle one
  int panel_px = 480;  // each of the two panels is this square (a 40 px title above)
  std::filesystem::path font = Font::kDefaultPath;  // labels; unloadable: a picture without them
};

/// Throws dataset::FormatError / EpisodeError for unreadable episodes.
Image render_preview(const std::filesystem::path& episode, const PreviewOptions& options = {});

}  // namespace omnidp::validation
