#pragma once
// The recorder, a sink: joint states, commands, raw LiDAR clouds and teleop steps pushed from
// any thread (never blocking: a bounded queue), time-stamped on the host clock, cropped and
// downsampled, written into episodes by one writer thread. No DDS and no sockets: what feeds
// it from the robot's wire is recorder::WireInput (wire_input.hpp).

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/robot/robot_link.hpp"

namespace omnidp::recorder {

struct RecorderOptions {
  std::filesystem::path out_dir = "episodes";
  dataset::EpisodeWriterOptions writer;  // task, operator, sim, precision
  lidar::PrepareOptions prepare;         // 1.3 m, 4096 points
  uint64_t seed = 1;                     // downsampling
  size_t queue_capacity = 8192;          // items per queue; beyond it samples are dropped, counted
  int64_t proprio_gap_ns = 20'000'000;   // a longer gap between joint-state samples is a warning
  int32_t min_cropped_points = 0;        // fewer points left after the crop is a warning
                                         // (0: points_per_frame, i.e. any frame that needs refill)
  // false: such frames are only counted (RecorderStats::sparse_frames, the saved episode's
  // summary; each frame's count is in /raw/lidar/num_cropped_points), for a known sparse scene
  bool warn_sparse_frames = true;
  void validate() const;
};

/// Counters since the recorder started (rates over the current episode).
struct RecorderStats {
  bool recording = false;
  double episode_s = 0;
  uint64_t proprio = 0, commands = 0, frames = 0, teleop = 0;  // written in this episode
  uint64_t sparse_frames = 0;                   // fewer than min_cropped_points after the crop
  uint64_t proprio_gaps = 0;                    // joint-state gaps longer than proprio_gap_ns
  std::array<uint64_t, 2> hand_unheard_rows{};  // joint-state rows with the left / right Dex3
                                                // hand not heard (its joints NaN)
  int64_t max_proprio_gap_ns = 0;
  uint64_t frame_gaps = 0;  // LiDAR frame intervals over 3 periods (300 ms)
  int64_t max_frame_gap_ns = 0;
  uint64_t frames_out_of_order = 0;          // not after the previous frame: left out
  uint64_t dropped = 0;                      // queue overflow, all streams
  uint64_t lidar_invalid = 0;                // skipped packets or malformed clouds
  std::array<uint64_t, 7> lidar_rejected{};  // Livox packets skipped, by lidar::PacketError
  uint64_t lidar_absurd_points = 0;          // dropped inside otherwise valid packets
  uint64_t lidar_late_points = 0;            // arrived after their frame was emitted
  uint64_t lidar_lost_packets = 0;           // udp_cnt gaps
  uint64_t lidar_clock_restarts = 0;         // the sensor's clock went back (power cycle)
  uint64_t arm_sdk_crc_absent = 0, arm_sdk_crc_bad = 0;  // rt/arm_sdk commands recorded without
                                                         // a (right) CRC, as the G1 accepts them
  uint64_t commands_dropped = 0;                         // rt/arm_sdk / rt/lowcmd samples dropped
                                  // (rt/lowcmd without its CRC, invalid values)
  double proprio_hz = 0, frames_hz = 0, commands_hz = 0;
  std::optional<uint64_t> disk_free_bytes;  // free space in out_dir; nullopt: could not be read
  std::string error;                        // the writer failed: what happened
};

/// What an input measured of itself, counted since it began: read for stats() and, over an
/// episode, for its `lidar_input` attribute. A part not measured stays nullopt.
struct InputCounters {
  std::optional<lidar::LivoxUdpStats> livox;         // the Livox UDP input
  bool livox_crc_checked = false;                    // its packets' CRCs were verified
  std::optional<robot::TopicStats> arm_sdk, lowcmd;  // the arm commands as received
};

/// An input feeding a recorder, asked for its own counters (any thread).
class RecorderInput {
 public:
  virtual ~RecorderInput() = default;
  virtual InputCounters counters() const = 0;
};

class Recorder {
 public:
  /// Prepares `options.out_dir`; starts no episode. `joint_names`: the 43 names of the episodes'
  /// joints (robot::RobotModel::joint_names()). Throws on bad options or directory.
  Recorder(const RecorderOptions& options, std::vector<std::string> joint_names);
  ~Recorder();  // an episode still open is finalized
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Inputs, from any thread; each returns at once. Outside an episode they are dropped (a
  // joint state is still noted for wait_for_robot).
  void push(const dataset::ProprioSample& sample);  // a joint state (rt/lowstate + hands)
  void push(const dataset::CommandSample& sample);  // the command in force on the wire
  void push(const dataset::TeleopSample& sample);   // one teleop step (/raw/teleop)
  /// A raw LiDAR cloud, xyz [m] interleaved in the LiDAR's frame, stamped `t_ns` [host ns] (its
  /// end): cropped and downsampled here, on the caller's thread. A cloud that ended before the
  /// episode began is left out.
  void push_cloud(int64_t t_ns, std::span<const float> xyz);
  /// A cloud that could not be decoded (counted in stats().lidar_invalid).
  void count_invalid_cloud();
  /// The input whose counters stats() and the episodes report; nullptr: none. The recorder
  /// holds it until it is replaced: set nullptr before destroying the input.
  void set_input(const RecorderInput* input);

  /// Waits until a joint state has been pushed or `timeout_s` passes; returns whether one was.
  bool wait_for_robot(double timeout_s) const;
  /// Starts a new episode file (next free index). Throws if one is open.
  void start_episode();
  /// Called on the writer thread the moment a data-quality problem appears (rate-limited to one
  /// message per kind per second): joint-state gap, sparse LiDAR frame, queue overflow.
  void on_warning(std::function<void(const std::string&)> callback);
  /// Finalizes the open episode and returns its path; nullopt if none was open.
  /// Throws dataset::EpisodeError if finalizing fails (the .partial stays for omnidp recover).
  std::optional<std::filesystem::path> stop_episode(int success = -1);

  struct SaveResult {
    std::optional<std::filesystem::path> path;  // nullopt: finalizing failed (see error)
    std::string error;
    RecorderStats stats;  // counts of the saved episode, all rows included
  };
  /// Stops recording now and lets the writer thread finish and finalize the episode, then calls
  /// `done` on that thread: a control loop never waits for the disk. Returns false if no episode
  /// was open. start_episode() waits for a save still in progress.
  bool save_episode_async(int success, std::function<void(const SaveResult&)> done);
  bool recording() const;
  /// A save_episode_async() is still finishing (start_episode() would wait for it).
  bool saving() const;
  /// Closes and deletes the open episode.
  void discard_episode();
  RecorderStats stats() const;
  /// The writer stopped on an error (disk full, ...); what was written stays recoverable.
  bool failed() const;
  /// What stopped the writer (empty: nothing); cheap, for a control loop.
  std::string error() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::recorder
