#pragma once
// A one-glance picture of an episode: top view of one LiDAR frame (colour = height) and the
// arm joint trajectories (measured solid, targets light) with that frame's time marked.

#include <cstdint>
#include <filesystem>

#include "omnidp/validation/image.hpp"

namespace omnidp::validation {

struct PreviewOptions {
  int64_t frame = -1;  // which LiDAR frame; -1: the middle one
  int panel_px = 480;  // each of the two panels is this square
};

/// Throws dataset::FormatError / EpisodeError for unreadable episodes.
Image render_preview(const std::filesystem::path& episode, const PreviewOptions& options = {});

}  // namespace omnidp::validation
