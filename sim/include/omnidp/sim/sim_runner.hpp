#pragma once
#include <array>
// `omnidp sim`: the simulated G1 speaking the robot's wire — rt/lowstate and hand states out,
// rt/lowcmd, rt/arm_sdk, rt/dex3/*/cmd and rt/omnidp/loco_cmd in (DDS), the locomotion service
// on rt/api/sport/{request,response}, the MID-360 as Livox
// UDP packets (and/or PointCloud2).

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/sim/loco_service.hpp"
#include "omnidp/sim/mujoco_world.hpp"

namespace omnidp::sim {

/// A pose never measured (before the first step): NaN, never zeros.
inline constexpr std::array<double, 4> kUnmeasuredPose = {
    std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
    std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};

struct SimOptions {
  robot::DdsOptions dds;  // domain 1 on lo by default (unitree_mujoco's convention)
  WorldOptions world;
  LidarModel lidar;
  bool lidar_udp = true;  // Livox SDK2 packets
  std::string lidar_host = "127.0.0.1";
  uint16_t lidar_port = 56301;  // point packets; IMU packets go to imu_port
  uint16_t imu_port = 56401;
  bool lidar_pointcloud2 = false;  // also publish 10 Hz PointCloud2 frames
  std::string pointcloud2_topic = "rt/livox/lidar";
  double speed = 1.0;  // real-time factor; 0: as fast as possible
  // Pacing: the simulation steps on a schedule (simulated time / speed after the start). Behind
  // it by up to max_lag_s of simulated time (a short stall), it steps flat out to catch up;
  // further behind (a freeze, a starved CPU), it gives the lag up and starts the schedule again
  // from now, as unitree_mujoco's simulate loop does (its syncMisalign, 0.1 s), rather than
  // publishing rt/lowstate at several times the robot's rate until it has caught up. The time
  // given up is counted (SimStats::lag_given_up_s), and the LiDAR's clock skips it, as a real
  // sensor's clock runs on through a stall of the host.
  double max_lag_s = 0.1;
  // Drive the process's clocks (omnidp/clock.hpp's simulated clock) while running: every stamp,
  // deadline and sleep of the process follows the simulated time, at whatever speed. Off: the
  // simulation paces itself on the host's clock and the process keeps that one.
  bool drive_process_clock = false;
  double duration_s = 0;           // 0: until stopped
  uint64_t seed = 1;               // range noise
  uint8_t mode_machine = 5;        // reported in rt/lowstate (G1 29-DoF)
  double command_timeout_s = 0.5;  // commands older than this are dropped (joints hold)
  // The G1's own (locomotion) controller as far as rt/arm_sdk sees it: it holds the waist and
  // arms (joints 12..28) at this nominal pose [rad] with these gains, compensating gravity;
  // rt/arm_sdk targets are blended with it by their weight (docs/sim.md). Zero: the URDF's zero
  // pose, arms straight down, which Unitree's arm example also starts from.
  std::array<double, 17> controller_pose{};
  double controller_kp = 60.0, controller_kd = 2.0;
  // The locomotion service on rt/api/sport/* (unitree_sdk2's LocoClient): SetVelocity moves the
  // pelvis, SetStandHeight sets its height (reached at height_rate_m_s). rt/omnidp/loco_cmd,
  // when fresh, takes precedence (its height is the pelvis height too, clamped the same).
  LocoServiceOptions loco;
  double height_rate_m_s = 0.2;
  double snapshot_period_s = 0.02;  // SimRunner::snapshot() is this fresh [s of simulated time]
  void validate() const;
};

struct SimStats {
  uint64_t steps = 0;
  double sim_time_s = 0;
  double wall_time_s = 0;
  uint64_t lowstates = 0;
  uint64_t hand_states = 0;
  uint64_t lidar_packets = 0;
  uint64_t lidar_points = 0;
  uint64_t commands = 0;                // LowCmd/HandCmd/loco samples applied
  uint64_t lowcmd_refused_mode_pr = 0;  // rt/lowcmd with mode_pr 1 (ankle A/B motors): refused
  LocoServiceStats loco;                // rt/api/sport requests
  /// Simulated time [s] stepped while a SetVelocity of the locomotion service was in force. Its
  /// duration runs on the host's clock, as on the robot; when the simulation lags behind real
  /// time (up to max_lag_s, caught up; beyond, given up: lag_given_up_s), this differs from the
  /// requested duration.
  double loco_velocity_sim_s = 0;
  std::array<double, 4> base_pose = kUnmeasuredPose;  // x, y, z [m], yaw [rad] at the end
  /// Simulated time [s] the pacing gave up: lags beyond max_lag_s, not caught up (speed > 0).
  double lag_given_up_s = 0;
  uint64_t lag_resyncs = 0;  // how many times it gave a lag up
};

class SimRunner {
 public:
  explicit SimRunner(const SimOptions& options);  // throws on DDS, socket or model errors
  ~SimRunner();
  /// Runs until duration_s or until `stop` becomes true. `progress` is called about once a second.
  SimStats run(const std::atomic<bool>& stop,
               const std::function<void(const SimStats&)>& progress = {});
  /// The world itself: not thread-safe, for use while run() is not running.
  World& world();
  /// The pelvis pose after the latest step (x, y, z [m], yaw [rad]); any thread, also while run()
  /// runs on another.
  std::array<double, 4> base_pose() const;

  /// The scene's movable objects and the simulated time, as of the latest snapshot (taken every
  /// snapshot_period_s of simulated time, and after the first step); any thread, also while
  /// run() runs on another. Empty bodies and NaN time before the first step.
  struct Snapshot {
    double sim_time_s = std::numeric_limits<double>::quiet_NaN();
    std::vector<World::FreeBody> bodies;
    std::array<double, 4> base_pose =
        kUnmeasuredPose;  // the pelvis in the world: x, y, z [m], yaw [rad]
    /// The robot's greatest push on the fixed scene (World::scene_contact) over every step since
    /// run() began, each part's own greatest [N] (trunk_legs_hardest: that step's hardest
    /// contact), and the simulated time of the first step whose trunk or legs touched it (NaN:
    /// none yet) with that step's hardest contact: whoever reads snapshots less often than they
    /// are taken misses no step. NaN (and empty) before the first step.
    World::SceneContact scene_contact_max{
        std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(), {}};
    double body_scene_first_touch_s = std::numeric_limits<double>::quiet_NaN();
    World::SceneTouch body_scene_first_touch;
    /// SimStats::lag_given_up_s as of the step before this snapshot [s of simulated time]: how
    /// far the simulation has fallen behind real time (x speed) beyond what it caught up; NaN
    /// before the first step.
    double lag_given_up_s = std::numeric_limits<double>::quiet_NaN();
  };
  Snapshot snapshot() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::sim
