#pragma once
// The 43-joint robot state assembled from rt/lowstate and both hand states, and the checks that
// keep malformed samples out (pure functions, no I/O).

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "omnidp/g1_layout.hpp"
#include "omnidp/robot/unitree_types.hpp"

namespace omnidp::robot {

// The joint layout (omnidp/g1_layout.hpp): body 0..28, left hand 29..35, right hand 36..42.
using g1::kFirstLeftHand;
using g1::kFirstRightHand;
using g1::kNumJoints;

enum class Hand { kLeft, kRight };

/// Joints never heard are NaN: the body's until the first rt/lowstate, a hand's until its
/// first rt/dex3/*/state (a G1 with its hands off sends none). Never 0, which is a pose.
constexpr std::array<double, kNumJoints> unheard_joints() {
  std::array<double, kNumJoints> a{};
  for (double& v : a) v = std::numeric_limits<double>::quiet_NaN();
  return a;
}

/// Latest measured state, episode joint order. Times are the host clock at receipt [UNIX ns]
/// (omnidp/clock.hpp).
struct RobotState {
  int64_t t_ns = 0;            // when the robot sent the rt/lowstate sample: its tick mapped
                               // to the host clock (robot/tick_clock.hpp); 0: none yet
  int64_t receive_t_ns = 0;    // its receipt
  int64_t left_hand_t_ns = 0;  // 0: no hand state yet (joints 29..35 are NaN)
  int64_t right_hand_t_ns = 0;
  std::array<double, kNumJoints> q = unheard_joints();    // [rad]
  std::array<double, kNumJoints> dq = unheard_joints();   // [rad/s]
  std::array<double, kNumJoints> tau = unheard_joints();  // [N·m]
  std::array<double, 4> imu_quat{1, 0, 0, 0};             // torso/pelvis IMU, w x y z
  std::array<double, 3> imu_gyro{};                       // [rad/s]
  std::array<double, 3> imu_acc{};                        // [m/s²]
  uint8_t mode_machine = 0;
  uint8_t mode_pr = 0;
  uint32_t tick = 0;
};

/// Copies body motors 0..28 and the IMU of `low` into `state`.
void apply_low_state(const LowState& low, int64_t t_ns, RobotState& state);
/// Copies the 7 motors of a Dex3-1 hand into joints 29..35 (left) or 36..42 (right).
void apply_hand_state(const HandState& hand, Hand side, int64_t t_ns, RobotState& state);
/// Sets a hand's q, dq and tau to NaN when its state is older than `stale_after_ns` at the
/// body's time stamp (or never came): a value not heard is not recorded as if it were.
/// Returns which hands were so marked (bit 0 left, bit 1 right).
int mark_unheard_hands(RobotState& state, int64_t stale_after_ns);

/// nullopt if usable, else why not: non-finite values in the 29 body motors or the IMU.
std::optional<std::string> check_low_state(const LowState& low);
/// nullopt if usable: exactly 7 motors, finite values.
std::optional<std::string> check_hand_state(const HandState& hand);
/// nullopt if safe to send: finite targets, non-negative finite gains (all 35 slots).
std::optional<std::string> check_low_command(const LowCommand& cmd);
/// nullopt if safe to send: exactly 7 motors, finite targets, non-negative gains.
std::optional<std::string> check_hand_command(const HandCommand& cmd);

}  // namespace omnidp::robot
