#pragma once
// What feeds a recorder from the robot's wire: joint states and the commands in force from a
// RobotLink (DDS), LiDAR clouds from the Livox UDP input or PointCloud2 on DDS. And
// WireRecorder, the recorder with its own link and input, as `omnidp record` and teleop use it.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/recorder/recorder.hpp"
#include "omnidp/robot/robot_link.hpp"

namespace omnidp::recorder {

enum class LidarInput { kLivoxUdp, kPointCloud2 };

/// Every raw cloud an input delivers, on its thread (the operator's view): xyz [m] interleaved,
/// LiDAR frame, stamped [host ns]. It must return at once.
using CloudTap = std::function<void(int64_t t_ns, std::span<const float> xyz)>;

struct WireInputOptions {
  LidarInput lidar_input = LidarInput::kLivoxUdp;
  lidar::LivoxUdpOptions udp;  // default 0.0.0.0:56301 / :56401
  std::string pointcloud2_topic = "rt/livox/lidar";
  CloudTap cloud_tap;  // also given each cloud, before the recorder (none: nobody)
};

/// The points of a PointCloud2 sample, xyz [m] interleaved; throws lidar::LidarError for a
/// cloud without float x, y, z fields or with inconsistent sizes.
std::vector<float> pointcloud2_xyz(const robot::PointCloud2& cloud);

/// The link options a recorder's link needs: it observes every command on the wire and sends
/// nothing (no locomotion service client).
robot::RobotLinkOptions recorder_link_options(const robot::DdsOptions& dds);

/// Feeds `sink` from `link` (made with recorder_link_options) and opens the LiDAR input. Both
/// must outlive it; it is the sink's input (set_input) until destroyed. With PointCloud2 the
/// link delivers clouds to the sink until the link itself is destroyed: destroy it first.
class WireInput final : public RecorderInput {
 public:
  /// Throws on set-up errors (the UDP port taken, ...).
  WireInput(Recorder& sink, robot::RobotLink& link, const WireInputOptions& options);
  ~WireInput() override;  // the sink gets no more input from it
  WireInput(const WireInput&) = delete;
  WireInput& operator=(const WireInput&) = delete;

  InputCounters counters() const override;
  /// UDP ports the Livox input listens on (0 with PointCloud2), useful when they were 0.
  uint16_t lidar_port() const;
  uint16_t imu_port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct WireRecorderOptions : RecorderOptions, WireInputOptions {
  robot::DdsOptions dds;  // domain 1 on lo by default (the simulator)
  void validate() const;
};

/// The recorder on the wire: a Recorder (the G1's joint names) fed by a RobotLink of its own
/// and a WireInput. Destroyed input first, then link, then the recorder's open episode.
class WireRecorder : public Recorder {
 public:
  /// Joins DDS and opens the LiDAR input; starts no episode. Throws on set-up errors.
  explicit WireRecorder(const WireRecorderOptions& options);
  ~WireRecorder();  // an open episode is finalized with the input's counters, then it stops
  uint16_t lidar_port() const { return input_->lidar_port(); }
  uint16_t imu_port() const { return input_->imu_port(); }

  /// What this recorder's link does not hear yet, one phrase each (empty: all of it): the
  /// robot's joint state (rt/lowstate), each Dex3 hand's state (with `hands`), and a writer on
  /// each of `command_topics` (those the sender in this process advertised,
  /// RobotLink::advertise_commands). Until it does, an episode records those joints as NaN.
  std::vector<std::string> unheard(const std::vector<std::string>& command_topics,
                                   bool hands) const;
  /// Waits until unheard() is empty, up to timeout_s of the host's steady clock (not a
  /// simulated one: discovery runs at the host's pace) or until `stop`; returns what is still
  /// unheard.
  std::vector<std::string> wait_until_heard(const std::vector<std::string>& command_topics,
                                            bool hands, double timeout_s,
                                            const std::atomic<bool>& stop) const;

 private:
  std::unique_ptr<robot::RobotLink> link_;
  std::unique_ptr<WireInput> input_;
};

}  // namespace omnidp::recorder
