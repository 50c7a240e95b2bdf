#pragma once
// Private to the converters: what export_episodes hands each format's writer. The episodes are
// read, checked and cut into sequences once (export.cpp); an ExportSink only writes them in its
// format, under the export's .partial path (renamed into place by export.cpp when it finished).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "omnidp/converters/export.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/h5.hpp"

namespace omnidp::converters::detail {

/// The shapes every sequence of one export has.
struct ExportLayout {
  int points = 0;      // P: points per frame kept (a prefix of the uniform sample)
  int state_dim = 0;   // columns of `state`
  int action_dim = 0;  // columns of `action`
  StateSelection state;
  ActionSelection action;
  CloudImageKind image = CloudImageKind::kNone;  // rendered images in each Sequence (or none)
  int image_size = 0;                            // [px]
  bool copy_point_chunks = false;                // every episode's point chunks copied as stored
  double frame_hz = 0;  // the episodes' median frame rate [Hz]; NaN: not known
};

/// The dataset name of the rendered image ("lidar_ego_depth", "lidar_top").
std::string image_name(CloudImageKind kind);

/// One exported sequence: frames [first_frame, first_frame + frames) of `episode`, all with a
/// measured joint state (a silence cuts an episode into several sequences).
struct Sequence {
  const dataset::EpisodeReader& episode;
  int64_t first_frame = 0, frames = 0;
  std::span<const double> state;   // frames × state_dim, finite
  std::span<const double> action;  // frames × action_dim, finite
  std::span<const double> qpos;    // frames × 43 [rad]
  std::span<const double> qvel;    // frames × 43 [rad/s]; empty unless the sink wants_qvel()
  // frames × state_dim: the velocity of each state column — dq for joint columns [rad/s], NaN
  // for loco-command columns (no velocity is measured for them); empty unless wants_qvel().
  std::span<const double> state_velocity;
  std::span<const uint8_t> images;  // frames × size × size × 3 (layout.image), else empty
  bool ends_episode = false;        // the episode's last sequence: its success label applies
};

/// A format's writer (MCAP's IWritable -> FileWriter: one interface, a class per output).
class ExportSink {
 public:
  virtual ~ExportSink() = default;
  /// Whether sequences must carry qvel (read from /raw/proprio/dq; the zarr has none).
  virtual bool wants_qvel() const = 0;
  /// Writes one sequence, in the order of the export. Throws with the file and dataset named.
  virtual void write(const Sequence& sequence) = 0;
  /// Completes the output; returns the bytes written. Called once, after the last write.
  virtual uint64_t finish() = 0;
  /// Adds what the format did to the frames or values (padding, clipping, warnings) to the
  /// result.
  virtual void report(ExportResult&) const {}
};

/// dp3-zarr: the DP3 / iDP3 ReplayBuffer (data/point_cloud, state, action; meta/episode_ends).
std::unique_ptr<ExportSink> make_dp3_zarr_sink(const std::filesystem::path& root,
                                               const ExportLayout& layout,
                                               const ExportOptions& options, int jobs);
/// act-hdf5: a directory of episode_N.hdf5 as ACT's EpisodicDataset reads them.
std::unique_ptr<ExportSink> make_act_hdf5_sink(const std::filesystem::path& dir,
                                               const ExportLayout& layout,
                                               const ExportOptions& options);
/// robomimic: one HDF5 file, data/demo_N as robomimic's SequenceDataset reads it.
std::unique_ptr<ExportSink> make_robomimic_sink(const std::filesystem::path& file,
                                                const ExportLayout& layout,
                                                const ExportOptions& options);

/// Frame k's points (points_per_frame × 3) into `xyz`: the stored chunk decoded directly when
/// the file allows it (fast_point_chunks), else through HDF5's filters.
void read_frame_points(const dataset::EpisodeReader& r, int64_t k, std::span<float> xyz);

/// The points of a sequence's frames, P per frame, frame by frame into a new [M, P, 3] float
/// dataset `name` of `parent` (chunked one frame each). `copy_chunks`: the episode's stored
/// chunks written as they are (H5Dwrite_chunk, the same shuffle + zstd pipeline; needs
/// P = points per frame and fast_point_chunks()), else uncompressed. `frames_out`: M — fewer
/// frames cut the sequence, more repeat its last frame; -1: M = frames.
void write_points(hid_t parent, const std::string& name, const Sequence& sequence, int points,
                  bool copy_chunks, int64_t frames_out = -1);

/// The sequence's rendered images as a new [M, S, S, 3] uint8 dataset `name` of `parent`, chunked
/// one frame each (as ACT's own image datasets).
void write_images(hid_t parent, const std::string& name, const Sequence& sequence, int size_px);

}  // namespace omnidp::converters::detail
