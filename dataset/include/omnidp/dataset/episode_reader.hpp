#pragma once
// Checked, streaming reader of one episode file.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "omnidp/dataset/samples.hpp"

namespace omnidp::dataset {

/// Root attributes of an episode (docs/format.md, "Root attributes").
struct EpisodeAttributes {
  std::string format;
  int64_t format_version = 0;
  std::string robot;
  std::string status;  // "complete" or "recovered"
  int success = -1;    // 1, 0, -1 (not labelled)
  bool sim = false;
  std::string task;
  std::string operator_name;
  std::string notes;  // extra attribute; empty when absent
  int episode_index = 0;
  int64_t start_time_ns = 0;
  int64_t end_time_ns = 0;
  std::string lidar_model;
  double crop_radius_m = 0;
  int points_per_frame = 0;
  std::string created_by;
  std::string lidar_precision;  // "float32" or "mm"; empty in files from other writers
  std::string lidar_input;      // extra: JSON counters of the Livox input; empty when not measured
  std::string imported_from;    // extra: the recorder an imported episode came from; else empty
  std::string missing;  // extra: what an imported episode lacks ("point_cloud, ..."); else empty
};

/// Everything stored for LiDAR frame k.
struct Frame {
  int64_t t_ns = 0;
  std::vector<float> xyz;  // points_per_frame × 3 [m]
  JointVector qpos{};
  ActionVector action{};
  LocoCommand loco{};
  int32_t num_raw_points = 0;
  int32_t num_cropped_points = 0;
};

/// One point-cloud chunk as stored on disk (one frame, after the filters), for decoding on
/// other threads: HDF5 is not thread-safe, decoding is.
struct StoredPointChunk {
  std::vector<uint8_t> bytes;
  uint32_t filter_mask = 0;  // HDF5: bit i set = filter i of the pipeline was skipped
};

/// Decodes a chunk of a shuffle + zstd point cloud (fast_point_chunks()) into xyz
/// (points_per_frame × 3). Thread-safe, no HDF5. Throws FormatError for a corrupt chunk.
void decode_point_chunk(const StoredPointChunk& chunk, std::span<float> xyz);

/// The chunk as one zstd frame of the byte-shuffled floats (what numcodecs' Shuffle filter +
/// Zstd compressor store for the same values): the stored bytes themselves when both filters
/// were applied, else the chunk decoded and encoded so (`level`). `floats`: the chunk's
/// element count (points_per_frame × 3). Thread-safe, no HDF5. Throws FormatError.
std::vector<uint8_t> shuffle_zstd_frame(StoredPointChunk chunk, size_t floats, int level = 3);

/// Raw streams with their own time axis.
enum class Stream { kProprio, kCommand, kTeleop };

/// Logical and on-disk size of one dataset.
struct DatasetStorage {
  std::string path;
  uint64_t logical_bytes = 0;  // elements × element size
  uint64_t stored_bytes = 0;   // after compression
};

/// Opens an episode and checks it against the format contract at construction; afterwards reads
/// only what is asked for (frames, rows, time ranges). Not thread-safe (HDF5 is not).
class EpisodeReader {
 public:
  /// Throws FormatError naming the file, the path inside it and what was expected, or
  /// EpisodeError when the file cannot be opened.
  explicit EpisodeReader(const std::filesystem::path& file);
  ~EpisodeReader();
  EpisodeReader(EpisodeReader&&) noexcept;
  EpisodeReader& operator=(EpisodeReader&&) noexcept;

  const std::filesystem::path& path() const;
  const EpisodeAttributes& attributes() const;
  const std::vector<std::string>& joint_names() const;
  const std::vector<std::string>& action_names() const;

  int64_t num_frames() const;
  /// /observations/t_ns, loaded at open [ns].
  const std::vector<int64_t>& frame_times() const;
  /// Frame k, 0 <= k < num_frames(); throws std::out_of_range otherwise.
  Frame frame(int64_t k) const;
  /// Points of frame k into `xyz` (points_per_frame × 3 floats).
  void read_points(int64_t k, std::span<float> xyz) const;
  /// True when the point cloud is stored one frame per chunk, shuffle + zstd (float32 files):
  /// read_point_chunk + decode_point_chunk then read it without HDF5's filter pipeline.
  bool fast_point_chunks() const;
  /// The stored bytes of frame k's point chunk (a direct chunk read).
  StoredPointChunk read_point_chunk(int64_t k) const;
  /// Frames whose time lies in [t0_ns, t1_ns), as [first, last).
  std::pair<int64_t, int64_t> frames_in(int64_t t0_ns, int64_t t1_ns) const;

  int64_t num_rows(Stream stream) const;
  /// Time stamps of a raw stream [ns].
  std::vector<int64_t> stream_times(Stream stream) const;
  /// Rows of a raw stream whose time lies in [t0_ns, t1_ns), as [first, last).
  std::pair<int64_t, int64_t> rows_in(Stream stream, int64_t t0_ns, int64_t t1_ns) const;
  std::vector<ProprioSample> read_proprio(int64_t first, int64_t count) const;
  std::vector<CommandSample> read_commands(int64_t first, int64_t count) const;
  std::vector<TeleopSample> read_teleop(int64_t first, int64_t count) const;

  /// Rows [first, first + count) of any numeric dataset, converted to double (row-major).
  std::vector<double> read_doubles(const std::string& dataset, int64_t first, int64_t count) const;
  /// Shape of any dataset.
  std::vector<uint64_t> shape(const std::string& dataset) const;
  /// Whether the file has this dataset (the extras are not in every file).
  bool has_dataset(const std::string& dataset) const;

  /// Sizes of every dataset in the file.
  std::vector<DatasetStorage> storage() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Rows of a numeric dataset read `block` rows at a time (streaming, bounded memory), as
/// doubles. row(i) stays valid until the next call: copy a row before asking for another.
class RowBlocks {
 public:
  RowBlocks(const EpisodeReader& reader, std::string dataset, int64_t rows, int64_t block = 2048);
  const double* row(int64_t i);
  size_t width() const { return width_; }

 private:
  const EpisodeReader& reader_;
  std::string dataset_;
  size_t width_ = 1;
  int64_t rows_, block_, first_ = 0, loaded_ = 0;
  std::vector<double> buf_;
};

}  // namespace omnidp::dataset
