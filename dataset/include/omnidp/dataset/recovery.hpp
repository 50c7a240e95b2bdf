#pragma once
// Turns the .partial left by a killed writer into a finished episode.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace omnidp::dataset {

struct RecoveryResult {
  std::filesystem::path partial;  // the input, removed on success
  std::filesystem::path episode;  // episode_NNNNNN.h5 with status "recovered"
  int64_t frames = 0;
  int64_t proprio_rows = 0;
  int64_t command_rows = 0;
  int64_t teleop_rows = 0;
  std::string note;  // why the copy stopped early, if it did
};

/// The .partial files in `dir`, sorted by name.
std::vector<std::filesystem::path> find_partial_episodes(const std::filesystem::path& dir);

/// Copies every complete row of `partial` into a new episode (via `.recovering`, so an
/// interrupted recovery can be run again), finalizes it with status "recovered" and deletes the
/// partial. Throws EpisodeError if the file is still locked by a live writer or holds nothing
/// readable; the partial is left untouched then.
RecoveryResult recover_episode(const std::filesystem::path& partial);

}  // namespace omnidp::dataset
