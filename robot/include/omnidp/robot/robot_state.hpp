#pragma once
// The 43-joint robot state assembled from rt/lowstate and both hand states, and the checks that
// keep malformed samples out (pure functions, no I/O).

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "omnidp/robot/unitree_types.hpp"

namespace omnidp::robot {

inline constexpr int kNumJoints = 43;     // body 0..28, left hand 29..35, right hand 36..42
inline constexpr int kFirstLeftHand = 29;
inline constexpr int kFirstRightHand = 36;

enum class Hand { kLeft, kRight };

/// Latest measured state, episode joint order. Times are host CLOCK_REALTIME at receipt [ns].
struct RobotState {
  int64_t t_ns = 0;                 // receipt of the rt/lowstate sample; 0: none yet
  int64_t left_hand_t_ns = 0;       // 0: no hand state yet (joints 29..35 stay 0)
  int64_t right_hand_t_ns = 0;
  std::array<double, kNumJoints> q{};    // [rad]
  std::array<double, kNumJoints> dq{};   // [rad/s]
  std::array<double, kNumJoints> tau{};  // [N·m]
  std::array<double, 4> imu_quat{1, 0, 0, 0};  // torso/pelvis IMU, w x y z
  std::array<double, 3> imu_gyro{};            // [rad/s]
  std::array<double, 3> imu_acc{};             // [m/s²]
  uint8_t mode_machine = 0;
  uint8_t mode_pr = 0;
  uint32_t tick = 0;
};

/// Copies body motors 0..28 and the IMU of `low` into `state`.
void apply_low_state(const LowState& low, int64_t t_ns, RobotState& state);
/// Copies the 7 motors of a Dex3-1 hand into joints 29..35 (left) or 36..42 (right).
void apply_hand_state(const HandState& hand, Hand side, int64_t t_ns, RobotState& state);

/// nullopt if usable, else why not: non-finite values in the 29 body motors or the IMU.
std::optional<std::string> check_low_state(const LowState& low);
/// nullopt if usable: exactly 7 motors, finite values.
std::optional<std::string> check_hand_state(const HandState& hand);
/// nullopt if safe to send: finite targets, non-negative finite gains (all 35 slots).
std::optional<std::string> check_low_command(const LowCommand& cmd);
/// nullopt if safe to send: exactly 7 motors, finite targets, non-negative gains.
std::optional<std::string> check_hand_command(const HandCommand& cmd);

}  // namespace omnidp::robot
