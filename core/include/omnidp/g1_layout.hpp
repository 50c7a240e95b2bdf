#pragma once
// The joint layout of the robot omnidp drives — a Unitree G1 with 29 body joints and two
// 7-joint Dex3-1 hands — and the locomotion command, defined once for every component.
//
// Episode joint order (docs/robot.md): body 0..28 in unitree_sdk2's order (legs 0..11, waist
// 12..14, left arm 15..21, right arm 22..28), then the left hand 29..35 and the right hand
// 36..42 (Dex3-1 motor order). The upper body is joints 15..42: an action, a command or a target
// of the upper body has 28 entries, index i for joint 15 + i (arms 0..13, then hands 14..27).

#include <array>
#include <cstdint>
#include <limits>

namespace omnidp::g1 {

inline constexpr int kNumBodyJoints = 29;  // legs, waist, arms: rt/lowstate's used slots
inline constexpr int kNumArmJoints = 7;    // one arm (shoulder 3, elbow, wrist 3)
inline constexpr int kNumHandJoints = 7;   // one Dex3-1 hand
inline constexpr int kNumJoints = kNumBodyJoints + 2 * kNumHandJoints;  // 43

inline constexpr int kFirstWaistJoint = 12;  // waist yaw, roll, pitch: 12..14
inline constexpr int kFirstLeftArm = 15;
inline constexpr int kFirstRightArm = kFirstLeftArm + kNumArmJoints;     // 22
inline constexpr int kFirstLeftHand = kNumBodyJoints;                    // 29
inline constexpr int kFirstRightHand = kFirstLeftHand + kNumHandJoints;  // 36

inline constexpr int kFirstUpperBodyJoint = kFirstLeftArm;               // 15
inline constexpr int kNumUpperBody = kNumJoints - kFirstUpperBodyJoint;  // 28
inline constexpr int kNumArmTargets = 2 * kNumArmJoints;    // upper-body index 0..13: both arms
inline constexpr int kNumHandTargets = 2 * kNumHandJoints;  // upper-body index 14..27: both hands

static_assert(kNumJoints == 43 && kNumUpperBody == 28 && kFirstRightHand == 36);
static_assert(kNumArmTargets + kNumHandTargets == kNumUpperBody);

/// Length of a locomotion command as stored: vx, vy, dyaw, height.
inline constexpr int kLocoDim = 4;

/// The locomotion command for the lower-body controller, in the robot's heading frame.
struct LocoCommand {
  double vx = 0;    // forward [m/s]
  double vy = 0;    // left [m/s]
  double dyaw = 0;  // yaw rate, counter-clockwise [rad/s]
  /// Pelvis height [m]; NaN when none was ever commanded (the robot keeps its own).
  double height = std::numeric_limits<double>::quiet_NaN();

  /// As stored in an episode row (/loco_command, /raw/command/loco): vx, vy, dyaw, height.
  std::array<double, kLocoDim> as_array() const { return {vx, vy, dyaw, height}; }
  static LocoCommand from_array(const std::array<double, kLocoDim>& a) {
    return {a[0], a[1], a[2], a[3]};
  }
  bool operator==(const LocoCommand&) const = default;
};

}  // namespace omnidp::g1
