#pragma once
// The episode format's one table (version 1, docs/format.md): every dataset an episode holds,
// with its path, dtype, shape, chunking, filter, unit and meaning. The writer creates the file
// from it, the reader checks a file against it, recovery copies by it, and the validator,
// exporters, replay and summaries take their paths from it: a dataset is added here or nowhere.
//
// Shapes are symbolic in the first dimension: M frames (/observations, /action, /loco_command,
// /raw/lidar), N joint-state samples (/raw/proprio), K commands (/raw/command), J teleop steps
// (/raw/teleop); the datasets of one symbol have the same length. P is the file's
// points_per_frame attribute (4096). Joint order and the 28 upper-body columns:
// omnidp/g1_layout.hpp. Frames: positions of point clouds are in the LiDAR's own frame, teleop
// poses in the robot's torso_link frame; times are host-clock UNIX ns (omnidp/clock.hpp).

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "omnidp/g1_layout.hpp"

namespace omnidp::dataset {

/// Dataset and group paths inside an episode file.
namespace path {
// Groups.
inline constexpr const char* kObservations = "/observations";
inline constexpr const char* kMeta = "/meta";
inline constexpr const char* kRaw = "/raw";
inline constexpr const char* kProprio = "/raw/proprio";
inline constexpr const char* kCommand = "/raw/command";
inline constexpr const char* kTeleop = "/raw/teleop";
inline constexpr const char* kSim = "/raw/sim";
inline constexpr const char* kLidar = "/raw/lidar";
// Frame-aligned [M, ...].
inline constexpr const char* kFrameTime = "/observations/t_ns";
inline constexpr const char* kPointCloud = "/observations/point_cloud";
inline constexpr const char* kQpos = "/observations/qpos";
inline constexpr const char* kAction = "/action";
inline constexpr const char* kLocoCommand = "/loco_command";
inline constexpr const char* kActionWeight = "/action_weight";
inline constexpr const char* kLidarRawPoints = "/raw/lidar/num_raw_points";
inline constexpr const char* kLidarCroppedPoints = "/raw/lidar/num_cropped_points";
// Names [43], [28].
inline constexpr const char* kJointNames = "/meta/joint_names";
inline constexpr const char* kActionNames = "/meta/action_names";
// Joint states [N, ...].
inline constexpr const char* kProprioTime = "/raw/proprio/t_ns";
inline constexpr const char* kProprioReceiveTime = "/raw/proprio/receive_t_ns";
inline constexpr const char* kProprioQ = "/raw/proprio/q";
inline constexpr const char* kProprioDq = "/raw/proprio/dq";
inline constexpr const char* kProprioTau = "/raw/proprio/tau";
inline constexpr const char* kProprioImuQuat = "/raw/proprio/imu_quat";
inline constexpr const char* kProprioImuGyro = "/raw/proprio/imu_gyro";
inline constexpr const char* kProprioImuAcc = "/raw/proprio/imu_acc";
// Commands [K, ...].
inline constexpr const char* kCommandTime = "/raw/command/t_ns";
inline constexpr const char* kCommandTarget = "/raw/command/q_target";
inline constexpr const char* kCommandLoco = "/raw/command/loco";
inline constexpr const char* kCommandArmWeight = "/raw/command/arm_weight";
inline constexpr const char* kCommandAllTargets = "/raw/command/q_target_all";
inline constexpr const char* kCommandSetMask = "/raw/command/set_mask";
// Teleop steps [J, ...].
inline constexpr const char* kTeleopTime = "/raw/teleop/t_ns";
inline constexpr const char* kTeleopHeadPose = "/raw/teleop/head_pose";
inline constexpr const char* kTeleopLeftWrist = "/raw/teleop/left_wrist_target";
inline constexpr const char* kTeleopRightWrist = "/raw/teleop/right_wrist_target";
inline constexpr const char* kTeleopIkSolution = "/raw/teleop/ik_solution";
inline constexpr const char* kTeleopIkOk = "/raw/teleop/ik_ok";
inline constexpr const char* kTeleopLatency = "/raw/teleop/latency_ns";
// The simulator's objects [S, ...] (episodes of a simulated task; dataset/sim_state.hpp).
inline constexpr const char* kSimTime = "/raw/sim/t_ns";
inline constexpr const char* kSimObjectPose = "/raw/sim/object_pose";
inline constexpr const char* kSimObjectNames = "/raw/sim/object_names";
inline constexpr const char* kSimBasePose = "/raw/sim/base_pose";
}  // namespace path

namespace schema {

enum class DType : uint8_t { kInt8, kUInt8, kInt32, kInt64, kFloat32, kFloat64, kString };

/// The first dimension of a dataset: a row count shared by a group of datasets, or none.
enum class Rows : uint8_t {
  kFrames,   // M
  kProprio,  // N
  kCommand,  // K
  kTeleop,   // J
  kSim,      // S: simulator snapshots (written whole when the episode is labelled)
  kFixed,    // /meta: a fixed length, no rows
};

/// How a dataset's chunks are stored.
enum class Filter : uint8_t {
  kNone,
  kShuffleDeflate,  // shuffle + the built-in deflate, level 4: readable without any plugin
  kShuffleZstd,     // shuffle + Zstandard (filter 32015) at the writer's zstd_level
  kPointCloud,      // lidar_precision "float32": shuffle + Zstandard; "mm": scale-offset to
                    // millimetres, then Zstandard
};

/// A row dimension equal to the file's points_per_frame attribute (P).
inline constexpr int kPoints = -1;
/// A row dimension equal to the number of simulated objects, /raw/sim/object_names (O).
inline constexpr int kObjects = -2;

/// One dataset of the format.
struct Dataset {
  const char* path;
  DType dtype;
  Rows rows;
  std::array<int, 2> row_dims;  // shape of one row (0: no such dimension; kPoints: P);
                                // for Rows::kFixed the whole shape
  int chunk_rows;               // rows per chunk (0: contiguous, Rows::kFixed)
  Filter filter;
  bool required;     // false: an extra, absent from files of older writers
  const char* unit;  // SI unit of the values ("" for none)
  const char* meaning;
};

inline constexpr int kFrameChunkRows = 1024;
inline constexpr int kProprioChunkRows = 500;  // 1 s at 500 Hz
inline constexpr int kStreamChunkRows = 256;   // commands, teleop steps

namespace table {  // the short names of the table below, nowhere else
using enum DType;
using enum Rows;
using enum Filter;
inline constexpr int kJ = g1::kNumJoints, kA = g1::kNumUpperBody, kL = g1::kLocoDim;
inline constexpr int kFc = kFrameChunkRows, kPc = kProprioChunkRows, kSc = kStreamChunkRows;

// clang-format off
inline constexpr Dataset kDatasets[] = {
  // path                            dtype     rows      row dims          chunk filter           required unit  meaning
  {path::kFrameTime,                 kInt64,   kFrames,  {0, 0},           kFc, kNone,          true,  "ns",    "frame time (its last point), host clock, strictly increasing"},
  {path::kPointCloud,                kFloat32, kFrames,  {kPoints, 3},     1,   kPointCloud,    true,  "m",     "x, y, z in the LiDAR frame; finite; norm <= crop_radius_m"},
  {path::kQpos,                      kFloat64, kFrames,  {kJ, 0},          kFc, kShuffleDeflate, true, "rad",   "joint positions at the frame time, interpolated between joint states at most kMaxQposGapNs apart; NaN when not measured"},
  {path::kAction,                    kFloat64, kFrames,  {kA, 0},          kFc, kShuffleDeflate, true, "rad",   "upper-body joint targets (joints 15..42) in force at the frame time"},
  {path::kLocoCommand,               kFloat64, kFrames,  {kL, 0},          kFc, kShuffleDeflate, true, "m/s, m/s, rad/s, m", "vx, vy, dyaw, height in force at the frame time; height NaN while none was commanded"},
  {path::kActionWeight,              kFloat64, kFrames,  {0, 0},           kFc, kShuffleDeflate, false, "",     "rt/arm_sdk weight (0..1) of the command row the action came from; NaN before the first command"},
  {path::kJointNames,                kString,  kFixed,   {kJ, 0},          0,   kNone,          true,  "",      "the 43 joint names, episode order"},
  {path::kActionNames,               kString,  kFixed,   {kA, 0},          0,   kNone,          true,  "",      "joint_names[15..42]"},
  {path::kProprioTime,               kInt64,   kProprio, {0, 0},           kPc, kShuffleZstd,   true,  "ns",    "when the robot sent the sample: its tick mapped to the host clock"},
  {path::kProprioQ,                  kFloat64, kProprio, {kJ, 0},          kPc, kShuffleZstd,   true,  "rad",   "measured joint positions; a hand not heard is NaN"},
  {path::kProprioDq,                 kFloat64, kProprio, {kJ, 0},          kPc, kShuffleZstd,   true,  "rad/s", "measured joint velocities"},
  {path::kProprioTau,                kFloat64, kProprio, {kJ, 0},          kPc, kShuffleZstd,   true,  "N m",   "measured joint torques"},
  {path::kProprioImuQuat,            kFloat64, kProprio, {4, 0},           kPc, kShuffleZstd,   true,  "",      "pelvis IMU orientation w, x, y, z"},
  {path::kProprioImuGyro,            kFloat64, kProprio, {3, 0},           kPc, kShuffleZstd,   true,  "rad/s", "pelvis IMU angular velocity"},
  {path::kProprioImuAcc,             kFloat64, kProprio, {3, 0},           kPc, kShuffleZstd,   true,  "m/s^2", "pelvis IMU acceleration"},
  {path::kProprioReceiveTime,        kInt64,   kProprio, {0, 0},           kPc, kShuffleZstd,   false, "ns",    "host receipt of the sample"},
  {path::kCommandTime,               kInt64,   kCommand, {0, 0},           kSc, kShuffleZstd,   true,  "ns",    "when the command was sent (or heard on the wire)"},
  {path::kCommandTarget,             kFloat64, kCommand, {kA, 0},          kSc, kShuffleZstd,   true,  "rad",   "upper-body targets in force"},
  {path::kCommandLoco,               kFloat64, kCommand, {kL, 0},          kSc, kShuffleZstd,   true,  "m/s, m/s, rad/s, m", "locomotion command in force; height NaN until one was commanded"},
  {path::kCommandArmWeight,          kFloat64, kCommand, {0, 0},           kSc, kShuffleZstd,   false, "",      "rt/arm_sdk weight the arm message in force was sent at; 1 for rt/lowcmd"},
  {path::kCommandAllTargets,         kFloat64, kCommand, {kJ, 0},          kSc, kShuffleZstd,   false, "rad",   "every joint the robot was told, in force; NaN when never commanded"},
  {path::kCommandSetMask,            kUInt8,   kCommand, {kJ, 0},          kSc, kShuffleZstd,   false, "",      "1 for the joints a message since the previous row set"},
  {path::kTeleopTime,                kInt64,   kTeleop,  {0, 0},           kSc, kShuffleZstd,   true,  "ns",    "teleop step time"},
  {path::kTeleopHeadPose,            kFloat64, kTeleop,  {7, 0},           kSc, kShuffleZstd,   true,  "m, 1",  "headset pose x, y, z, qw, qx, qy, qz (torso_link frame)"},
  {path::kTeleopLeftWrist,           kFloat64, kTeleop,  {7, 0},           kSc, kShuffleZstd,   true,  "m, 1",  "left wrist target pose (torso_link frame)"},
  {path::kTeleopRightWrist,          kFloat64, kTeleop,  {7, 0},           kSc, kShuffleZstd,   true,  "m, 1",  "right wrist target pose (torso_link frame)"},
  {path::kTeleopIkSolution,          kFloat64, kTeleop,  {g1::kNumArmTargets, 0}, kSc, kShuffleZstd, true, "rad", "IK solution: left arm joints 15..21, then right 22..28"},
  {path::kTeleopIkOk,                kInt8,    kTeleop,  {0, 0},           kSc, kShuffleZstd,   true,  "",      "1 if the solve converged within tolerance"},
  {path::kTeleopLatency,             kInt64,   kTeleop,  {3, 0},           kSc, kShuffleZstd,   false, "ns",    "XR sample age at the step, IK time of both arms, time to publish the commands"},
  {path::kLidarRawPoints,            kInt32,   kFrames,  {0, 0},           kFc, kNone,          true,  "",      "points the frame had before the crop"},
  {path::kLidarCroppedPoints,        kInt32,   kFrames,  {0, 0},           kFc, kNone,          true,  "",      "points within crop_radius_m before sampling to P"},
  {path::kSimTime,                   kInt64,   kSim,     {0, 0},           kSc, kShuffleZstd,   false, "ns",    "host time of the simulator snapshot"},
  {path::kSimObjectPose,             kFloat64, kSim,     {kObjects, 7},    kSc, kShuffleZstd,   false, "m, 1",  "each movable object's pose in the world: x, y, z, qw, qx, qy, qz"},
  {path::kSimObjectNames,            kString,  kFixed,   {kObjects, 0},    0,   kNone,          false, "",      "the objects of object_pose, in its order (the task's bodies)"},
  {path::kSimBasePose,               kFloat64, kSim,     {4, 0},           kSc, kShuffleZstd,   false, "m, rad", "the robot's pelvis in the world (the simulator's base): x, y, z, yaw; absent in older files"},
};
// clang-format on
}  // namespace table

/// Every dataset of the format, in the table's order.
inline constexpr std::span<const Dataset> datasets() { return table::kDatasets; }

/// The table's entry for `path`; throws std::out_of_range naming it when the format has none.
const Dataset& dataset(std::string_view path);

/// "M", "N", "K", "J", "S" (empty for Rows::kFixed).
std::string_view rows_symbol(Rows rows);

/// The row dimensions of `d` as numbers (P replaced by `points_per_frame`, O by `objects`),
/// without the rows.
std::vector<uint64_t> row_shape(const Dataset& d, int points_per_frame, int objects = 0);

/// "[M, P, 3]", "[N, 43]", "[43]".
std::string shape_text(const Dataset& d);

/// "int64", "float32", "string", ...
std::string_view dtype_name(DType t);

/// The group of a raw stream's datasets ("/raw/proprio" for Rows::kProprio, ...); nullptr for
/// frame-aligned and /meta datasets.
const char* stream_group(Rows rows);

}  // namespace schema
}  // namespace omnidp::dataset
