#pragma once
// Episodes -> training formats: DP3 / iDP3 zarr, ACT HDF5, robomimic HDF5 (docs/converters.md).
// Streaming with bounded memory; the output appears only when complete (a failed export leaves
// nothing behind).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "omnidp/converters/selection.hpp"

namespace omnidp::converters {

enum class ExportFormat { kDp3Zarr, kActHdf5, kRobomimic };

struct ExportProgress {
  int episode = 0, episodes = 0;  // episodes done / to do
  int64_t frames = 0;             // frames written so far
  int64_t frames_total = 0;
};

struct ExportOptions {
  int points = 4096;                       // points per frame kept (a prefix of the uniform sample)
  StateSelection state{StatePart::kQpos};  // the state's parts (selection.hpp)
  ActionSelection action{ActionPart::kUpper};  // the action's parts
  bool success_only = false;                   // only episodes labelled success = 1
  std::vector<int> episode_indices;            // only these episode indices (empty: all)
  int jobs = 0;                                // worker threads; 0: all cores
  bool force = false;                          // replace an existing output
  bool skip_invalid = false;  // skip episodes that cannot be read instead of failing
  // Leave out each episode's leading and trailing frames whose action was sent below this
  // arm weight (/action_weight: the take-over and hand-back ramps, and frames before the first
  // command). Frames below it in the middle stay (the sequence is not cut) and are counted.
  std::optional<double> min_weight;
  std::string compressor = "zstd";  // dp3-zarr Blosc compressor: zstd (DP3's convert script), lz4
                                    // (ReplayBuffer's default; ~6x faster, ~5 % larger), blosclz
  int clevel = 3;                   // Blosc level (1..9)
  std::function<void(const ExportProgress&)> progress;
  void validate() const;
};

struct ExportResult {
  std::filesystem::path output;
  int episodes = 0;
  int64_t frames = 0;
  uint64_t bytes_read = 0;  // episode files read
  uint64_t bytes_written = 0;
  double seconds = 0;
  std::vector<std::string> skipped;  // "episode_000004.h5: why"
  int64_t frames_trimmed = 0;        // left out by min_weight
  int64_t frames_below_weight = 0;   // kept although below min_weight (in the middle)
  // Frames in a joint-state silence over 100 ms (their qpos is NaN, docs/format.md): left out;
  // the episode's runs of measured frames around them are exported as episodes of their own.
  int64_t frames_unmeasured = 0;
  std::vector<std::string>
      split;  // "episode_000004.h5: 20 of 80 frames ... left out; 2 sequences exported"
  int state_dim = 0, action_dim = 0;
};

/// Episode files of `inputs` (files or dataset directories), sorted, filtered by the options'
/// index selection (the success filter is applied while exporting).
std::vector<std::filesystem::path> list_episodes(const std::vector<std::filesystem::path>& inputs,
                                                 const ExportOptions& options);

/// Throws std::runtime_error (or dataset::FormatError) naming the episode and what is wrong.
ExportResult export_episodes(ExportFormat format, const std::vector<std::filesystem::path>& inputs,
                             const std::filesystem::path& output, const ExportOptions& options);

}  // namespace omnidp::converters
