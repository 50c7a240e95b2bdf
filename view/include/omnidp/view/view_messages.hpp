#pragma once
// What the headset page draws, as messages (pure, no I/O; docs/teleop.md "What the headset
// shows"):
//   cloud  binary: the LiDAR's points in its own frame, int16 per coordinate (`scale_m` each);
//   robot  JSON: the LiDAR's pose over the floor, both arms' measured chain and IK targets;
//   hud    JSON: recording, link state, IK share, latency, warnings, the last save.
// The floor frame F: origin on the floor under the pelvis, z up, x the pelvis' heading.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnidp/robot/robot_model.hpp"
#include "omnidp/robot/robot_state.hpp"

namespace omnidp::view {

class ViewError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// --- Cloud messages ----------------------------------------------------------------------------
// Layout (little-endian), kCloudHeaderBytes then count × 3 int16:
//   0 "ODVC"  4 u8 version (1)  5 u8 kind  6 u16 0  8 i64 t_ns  16 u32 count  20 u32 raw_points
//   24 f32 scale_m  28 f32 crop_radius_m (NaN: not cropped)  32 int16 x, y, z per point

enum class CloudKind : uint8_t {
  kFull = 1,     // the whole scan (decimated to max_points if longer)
  kCropped = 2,  // cropped and downsampled as an episode records it
};

inline constexpr size_t kCloudHeaderBytes = 32;
inline constexpr uint8_t kCloudVersion = 1;

struct CloudMessage {
  CloudKind kind = CloudKind::kFull;
  int64_t t_ns = 0;           // the frame's time [host ns]
  uint32_t raw_points = 0;    // points of the scan before invalid ones and decimation
  float scale_m = 0.001f;     // metres per unit
  float crop_radius_m = NAN;  // kCropped: the crop radius [m]
  std::vector<float> xyz;     // count × 3 [m], LiDAR frame (decoded: quantised values)
};

/// Encodes the points of `xyz` (count × 3 [m], LiDAR frame) that are returns — finite, not
/// (0, 0, 0), within 1 km —, at most
/// `max_points` (a longer scan keeps every k-th point, in scan order). The scale is 1 mm, or
/// coarser (a multiple of 1 mm) when a point lies beyond 32.767 m: no point is clipped.
/// Writes into `out` (reused). Throws ViewError for max_points 0 or xyz not a multiple of 3.
void encode_cloud(CloudKind kind, int64_t t_ns, std::span<const float> xyz, size_t max_points,
                  float crop_radius_m, std::string& out);

/// Decodes a cloud message; throws ViewError naming what is wrong (tests, fuzzing).
CloudMessage decode_cloud(std::span<const uint8_t> bytes);

// --- The robot ---------------------------------------------------------------------------------

/// Measured arm chain points and IK targets in F [m].
struct RobotView {
  int64_t t_ns = 0;  // the joint state's time [host ns]
  Eigen::Isometry3d floor_T_lidar = Eigen::Isometry3d::Identity();
  double pelvis_height_m = NAN;  // above the lower sole
  // Per arm (left, right): shoulder, elbow, wrist (wrist_yaw_link) and the end-effector point
  // the IK steers, from forward kinematics of the measured joints.
  std::array<std::array<Eigen::Vector3d, 4>, 2> arm{};
  std::array<std::optional<Eigen::Vector3d>, 2> target;  // the IK's wrist target; none: held
  std::array<bool, 2> engaged{}, ik_ok{};
};

/// Kinematic facts RobotView needs from the model (made once).
struct RobotViewModel {
  const robot::RobotModel* model = nullptr;
  int pelvis = -1, torso = -1, lidar = -1;
  std::array<int, 2> sole{-1, -1};                // left / right ankle_roll_link
  std::array<std::array<int, 3>, 2> arm_links{};  // shoulder pitch, elbow, wrist yaw links
  Eigen::Vector3d ee_offset_m{0.05, 0, 0};        // the IK's end-effector point in wrist_yaw
  // The ankle roll axis above the sole [m]: the simulator's ankle collision sphere radius
  // (sim/src/mujoco_world.cpp), which stands the pelvis at its 0.793 m.
  double sole_below_ankle_m = 0.035;
  // The G1's head MID-360 is mounted inverted: its own frame is mid360_link turned π about x
  // (docs/lidar.md; the simulator's LidarModel::upside_down).
  bool lidar_upside_down = true;
  /// Throws std::out_of_range naming a link the model lacks.
  static RobotViewModel make(const robot::RobotModel& model);
};

/// Where the robot is, in F: the pelvis' roll and pitch from the IMU (yaw dropped), its height
/// from the lower ankle, the arms from FK of `measured.q`. Targets in torso_link (the IK's
/// frame) are given per arm when that arm is engaged. `data` is the FK workspace.
RobotView robot_view(const RobotViewModel& m, robot::KinematicsData& data,
                     const robot::RobotState& measured,
                     const std::array<std::optional<Eigen::Isometry3d>, 2>& torso_T_target,
                     const std::array<bool, 2>& engaged, const std::array<bool, 2>& ik_ok);

/// {"type":"robot", "t_ns", "floor_T_lidar" (16, column-major), "pelvis_height_m",
///  "arms": [[[x,y,z] × 4] × 2], "targets": [[x,y,z] | null × 2], "engaged", "ik_ok"}.
std::string robot_message(const RobotView& view);

// --- The HUD -----------------------------------------------------------------------------------

/// What the operator reads at a glance. A value not measured is nullopt (shown as "--").
struct HudState {
  bool recording = false;
  int episode = 0;       // the episode recording now (1-based in this session); 0: none
  double episode_s = 0;  // its length so far [s]
  int saved = 0, discarded = 0, failed = 0;
  bool robot_ok = false;              // fresh rt/lowstate
  std::vector<std::string> stale;     // streams not heard: "rt/lowstate", "left hand", ...
  std::optional<double> lidar_hz;     // frames in the last second; nullopt: never heard
  std::optional<double> ik_ok_share;  // engaged steps whose IK reached, last ~10 s
  std::optional<double> xr_to_wire_p50_ms, xr_to_wire_p99_ms;
  std::optional<double> loop_hz;
  std::string phase;                  // the command filter: idle, ramping up, ...
  std::vector<std::string> warnings;  // OTHER WRITER, hand not heard, disk errors, ...
  std::string last_save;              // the last save's summary ("" none yet)
  std::optional<double> disk_free_gb;
};

/// {"type":"hud", ...} with the fields of HudState (nullopt: null).
std::string hud_message(const HudState& hud);

}  // namespace omnidp::view
