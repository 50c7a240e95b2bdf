#pragma once
// One record of each stream an episode stores. Time is the host clock in UNIX nanoseconds
// (host_clock.hpp: a wall-clock step does not move it).

#include <array>
#include <cstdint>
#include <limits>
#include <span>

#include "omnidp/dataset/format.hpp"

namespace omnidp::dataset {

using JointVector = std::array<double, kNumJoints>;    // episode joint order [rad, rad/s, N·m]
using ActionVector = std::array<double, kNumActions>;  // targets of joints 15..42 [rad]
using g1::LocoCommand;  // vx, vy [m/s], dyaw [rad/s], height [m] (omnidp/g1_layout.hpp)
using Pose7 = std::array<double, kPoseDim>;  // x, y, z [m], qw, qx, qy, qz

/// Robot state as received (rt/lowstate + both hand states), one row of /raw/proprio.
struct ProprioSample {
  int64_t t_ns = 0;                            // when the robot sent it (its tick on the
                                               // host clock) [ns]
  int64_t receive_t_ns = 0;                    // receipt [ns]; 0: not known (older files)
  JointVector q{};                             // joint positions [rad]
  JointVector dq{};                            // joint velocities [rad/s]
  JointVector tau{};                           // estimated joint torques [N·m]
  std::array<double, 4> imu_quat{1, 0, 0, 0};  // w, x, y, z
  std::array<double, 3> imu_gyro{};            // [rad/s]
  std::array<double, 3> imu_acc{};             // [m/s²]
};

inline JointVector nan_joints() {
  JointVector v;
  v.fill(std::numeric_limits<double>::quiet_NaN());
  return v;
}

/// Upper-body targets and locomotion command sent to the robot, one row of /raw/command.
struct CommandSample {
  int64_t t_ns = 0;         // send time [ns]
  ActionVector q_target{};  // [rad]
  LocoCommand loco{};       // [vx, vy, dyaw, height]
  // How much of q_target the robot applied: the rt/arm_sdk blend weight (0..1) of the arm
  // message in force, 1 for rt/lowcmd (full control); NaN: no arm message yet.
  double arm_weight = std::numeric_limits<double>::quiet_NaN();
  // Every joint the robot was told, episode order (body 0..28 — waist and legs included —, then
  // the hands), in force at this row; NaN for a joint never commanded.
  JointVector q_target_all = nan_joints();
  // 1 for the joints a message since the previous row set (rt/arm_sdk: 12..28 whatever each
  // motor's mode, as the G1 applies them; rt/lowcmd: its slots with mode 1; rt/dex3/*/cmd: 7).
  std::array<uint8_t, kNumJoints> set_mask{};
};

/// One teleop control step, one row of /raw/teleop. Poses in torso_link coordinates.
struct TeleopSample {
  int64_t t_ns = 0;
  Pose7 head_pose{0, 0, 0, 1, 0, 0, 0};
  Pose7 left_wrist_target{0, 0, 0, 1, 0, 0, 0};
  Pose7 right_wrist_target{0, 0, 0, 1, 0, 0, 0};
  std::array<double, kIkDim> ik_solution{};  // left arm 15..21 then right arm 22..28 [rad]
  bool ik_ok = false;                        // solve converged within tolerance
  /// Per-stage latency of this step [ns]: age of the XR sample when the step began, IK time
  /// (both arms), time to publish the commands. /raw/teleop/latency_ns (extra dataset).
  std::array<int64_t, 3> latency_ns{};
};

/// One prepared LiDAR frame: exactly points_per_frame points, LiDAR frame, within the crop radius.
struct LidarFrame {
  int64_t t_ns = 0;                // frame time [ns], strictly increasing within an episode
  std::span<const float> xyz;      // points_per_frame × 3, row-major x, y, z [m]
  int32_t num_raw_points = 0;      // points the sensor delivered for this frame
  int32_t num_cropped_points = 0;  // points left after the crop, before resampling to the count
};

}  // namespace omnidp::dataset
