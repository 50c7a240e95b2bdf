#pragma once
// Crash-safe writer of one episode file (docs/format.md, "Writing and crash safety").

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/samples.hpp"

namespace omnidp::dataset {

/// How LiDAR coordinates are stored.
enum class LidarPrecision {
  kFloat32,     // lossless float32, shuffle + Zstandard (default, the contract's layout)
  kMillimetre,  // HDF5 scale-offset filter, 3 decimal digits: ~3x smaller, any reader decodes it
};

struct EpisodeWriterOptions {
  std::string task;                                     // free text, may be empty
  std::string operator_name;                            // free text, may be empty
  std::string notes;                                    // free text (root attribute 'notes', extra)
  std::map<std::string, std::string> extra_attributes;  // more root string attributes (imports)
  bool sim = false;                                     // recorded from the simulator
  int points_per_frame = kDefaultPointsPerFrame;        // points in every LiDAR frame
  double crop_radius_m = kDefaultCropRadiusM;           // every point's norm is at most this [m]
  std::array<double, 3> ee_offset_m{0.05, 0.0, 0.0};    // end-effector in wrist_yaw link [m]
  int zstd_level = 3;  // Zstandard level for point clouds and raw streams (1..19)
  LidarPrecision lidar_precision = LidarPrecision::kFloat32;
  int64_t flush_interval_ns = 250'000'000;  // data older than this is on disk; must be < 1 s
  bool sync_to_disk = true;                 // fsync at each flush (power loss, not only kill -9)
  bool compact_on_finalize = true;          // finalize() drops the space SWMR appends left unused
  std::optional<int64_t> start_time_ns;     // episode start [UNIX ns]; default: now
  std::optional<int> episode_index;         // default: next free index in the directory

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Makes the dataset directory `dir` (and its parents) if missing. Throws EpisodeError when it
/// is not a directory afterwards or episodes cannot be written there (the system's reason).
void prepare_dataset_directory(const std::filesystem::path& dir);

/// Writes `episode_NNNNNN.h5.partial` in a directory, then renames it to `.h5` on finalize().
/// All HDF5 work happens on the calling thread; use one writer from one thread only.
/// The file is in HDF5 SWMR-write mode from creation to close: a process killed at any moment
/// leaves a file that `recover_episode` turns into an episode, missing at most the data appended
/// since the last flush (flush_interval_ns). Flushes happen inside the append calls and poll().
class EpisodeWriter {
 public:
  /// Creates the next free episode in `dir` (created if missing). `joint_names`: the 43 joint
  /// names in episode order, as the robot model gives them (robot::RobotModel::joint_names(),
  /// read from the URDF), each once. Throws std::invalid_argument on bad names or options,
  /// EpisodeError on the file.
  EpisodeWriter(const std::filesystem::path& dir, std::vector<std::string> joint_names,
                const EpisodeWriterOptions& options = {});
  /// Creates exactly `file` (any name; finalize() renames it to episode_<index>.h5 beside it).
  /// `options.episode_index` must be set. Used by recovery.
  static std::unique_ptr<EpisodeWriter> create_at(const std::filesystem::path& file,
                                                  std::vector<std::string> joint_names,
                                                  const EpisodeWriterOptions& options);
  ~EpisodeWriter();  // not finalized: flushes and closes, the .partial stays for recovery
  EpisodeWriter(const EpisodeWriter&) = delete;
  EpisodeWriter& operator=(const EpisodeWriter&) = delete;

  /// Appends one LiDAR frame. Throws on a wrong point count, a non-finite point, a point beyond
  /// the crop radius, or a time not after the previous frame's.
  void append(const LidarFrame& frame);
  /// Appends one row to the proprio / command / teleop stream; times must not go backwards.
  void append(const ProprioSample& sample);
  void append(const CommandSample& sample);
  void append(const TeleopSample& sample);

  /// Label stored in the `success` attribute: 1 success, 0 failure, -1 not labelled.
  void set_success(int success);
  /// An extra root string attribute known only at the end (e.g. `lidar_input`, the counters of
  /// what the LiDAR input rejected during the episode), written by finalize(). Same key rules as
  /// extra_attributes.
  void set_final_attribute(const std::string& key, const std::string& value);

  /// Flushes if flush_interval_ns has passed since the last flush. Call it when idle.
  void poll();
  /// Writes everything appended so far to disk now.
  void flush();

  /// Fills the frame-aligned datasets, writes the end attributes, closes and renames the file to
  /// episode_NNNNNN.h5. Returns the final path. `status` is "complete" or "recovered".
  std::filesystem::path finalize(const std::string& status = "complete");

  /// Empty, or why the last finalize() kept the uncompacted file (the episode is complete).
  const std::string& compaction_error() const;
  /// Current file path (the .partial until finalize()).
  const std::filesystem::path& path() const;
  int episode_index() const;
  int64_t num_frames() const;
  int64_t num_proprio() const;
  int64_t num_commands() const;
  int64_t num_teleop() const;

 private:
  struct Impl;
  EpisodeWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::dataset
