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

#include "omnidp/converters/cloud_image.hpp"
#include "omnidp/converters/selection.hpp"

namespace omnidp::converters {

enum class ExportFormat { kDp3Zarr, kActHdf5, kRobomimic };

/// dp3-zarr point-cloud chunks: copied as stored (HDF5's shuffle + zstd chunk bytes are what
/// numcodecs' Shuffle + Zstd store), or decoded and recompressed with Blosc.
enum class PointChunks {
  kAuto,  // copy when every episode allows it (float32 shuffle + zstd, --points 4096), else recode
  kCopy,  // copy; refused naming the episode that does not allow it
  kRecode,  // Blosc (compressor, clevel), chunks of 100 frames as DP3's convert script writes
};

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
  bool skip_invalid = false;  // skip episodes that cannot be read or hold a NaN to export
  // Leave out each episode's leading and trailing frames whose action was sent below this
  // arm weight (/action_weight: the take-over and hand-back ramps, and frames before the first
  // command). Frames below it in the middle stay (the sequence is not cut) and are counted.
  std::optional<double> min_weight;
  std::string compressor = "zstd";  // dp3-zarr Blosc compressor: zstd (DP3's convert script), lz4
                                    // (ReplayBuffer's default; ~6x faster, ~5 % larger), blosclz
  int clevel = 3;                   // Blosc level (1..9); also the copied chunks' zstd level
  PointChunks point_chunks = PointChunks::kAuto;  // dp3-zarr point clouds
  // A rendered image of each frame's cloud (cloud_image.hpp), a camera stand-in: ACT
  // /observations/images/lidar_<kind>, DP3 data/img, robomimic obs/lidar_<kind>. kNone: none.
  CloudImageKind image = CloudImageKind::kNone;
  int image_size = 84;  // [px], height = width
  // act-hdf5: every episode file exactly this many frames — shorter ones padded by repeating
  // their last frame (marked in /observations/is_pad), longer ones cut (counted). ACT's
  // statistics stack whole episodes, so they must have one length.
  std::optional<int64_t> pad_to;
  // robomimic: actions scaled into [-1, 1] by the URDF joint limits (loco parts by the teleop's
  // caps); per-column scale and offset kept as data attributes action_scale / action_offset
  // (raw = normalised × scale + offset). Values beyond the limits are clipped and counted.
  bool normalize_actions = false;
  // robomimic: the share of demos listed in mask/valid (robomimic's split: int(fraction × N),
  // evenly spread); the rest in mask/train.
  double val_fraction = 0.1;
  // Episodes without point clouds (imported: attribute `missing` lists point_cloud) mixed with
  // LiDAR episodes, or frame rates differing by over 10 %, are refused unless allowed.
  bool allow_mixed = false;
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
  std::string point_chunks;           // dp3-zarr: which path ran, and why ("copied as stored")
  int64_t frames_padded = 0;          // --pad-to: frames added
  int64_t frames_cut = 0;             // --pad-to: frames left out at the ends of long episodes
  int64_t action_values_clipped = 0;  // --normalize-actions: values beyond the limits
  std::vector<std::string> warnings;  // e.g. episodes without point clouds
};

/// Episode files of `inputs` (files or dataset directories), sorted, filtered by the options'
/// index selection (the success filter is applied while exporting).
std::vector<std::filesystem::path> list_episodes(const std::vector<std::filesystem::path>& inputs,
                                                 const ExportOptions& options);

/// Throws std::runtime_error (or dataset::FormatError) naming the episode and what is wrong.
ExportResult export_episodes(ExportFormat format, const std::vector<std::filesystem::path>& inputs,
                             const std::filesystem::path& output, const ExportOptions& options);

}  // namespace omnidp::converters
