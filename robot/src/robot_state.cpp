#include "omnidp/robot/robot_state.hpp"

#include <cmath>

namespace omnidp::robot {
namespace {

bool finite(float v) { return std::isfinite(v); }

template <size_t N>
bool all_finite(const std::array<float, N>& a) {
  for (float v : a)
    if (!finite(v)) return false;
  return true;
}

std::optional<std::string> check_imu(const ImuState& imu, const char* where) {
  if (!all_finite(imu.quaternion) || !all_finite(imu.gyroscope) || !all_finite(imu.accelerometer) ||
      !all_finite(imu.rpy))
    return std::string(where) + ": non-finite IMU value";
  return std::nullopt;
}

std::optional<std::string> check_motor_state(const MotorState& m, int i) {
  if (!finite(m.q) || !finite(m.dq) || !finite(m.tau_est))
    return "motor_state[" + std::to_string(i) + "] has a non-finite value";
  return std::nullopt;
}

std::optional<std::string> check_motor_command(const MotorCommand& m, int i) {
  if (!finite(m.q) || !finite(m.dq) || !finite(m.tau) || !finite(m.kp) || !finite(m.kd))
    return "motor_cmd[" + std::to_string(i) + "] has a non-finite value";
  if (m.kp < 0 || m.kd < 0) return "motor_cmd[" + std::to_string(i) + "] has a negative gain";
  return std::nullopt;
}

}  // namespace

void apply_low_state(const LowState& low, int64_t t_ns, RobotState& state) {
  state.t_ns = state.receive_t_ns = t_ns;
  for (int j = 0; j < kBodyJoints; ++j) {
    const MotorState& m = low.motor_state[j];
    state.q[j] = m.q;
    state.dq[j] = m.dq;
    state.tau[j] = m.tau_est;
  }
  for (int i = 0; i < 4; ++i) state.imu_quat[i] = low.imu_state.quaternion[i];
  for (int i = 0; i < 3; ++i) {
    state.imu_gyro[i] = low.imu_state.gyroscope[i];
    state.imu_acc[i] = low.imu_state.accelerometer[i];
  }
  state.mode_machine = low.mode_machine;
  state.mode_pr = low.mode_pr;
  state.tick = low.tick;
}

void apply_hand_state(const HandState& hand, Hand side, int64_t t_ns, RobotState& state) {
  const int first = side == Hand::kLeft ? kFirstLeftHand : kFirstRightHand;
  for (int i = 0; i < kHandJoints && i < static_cast<int>(hand.motor_state.size()); ++i) {
    state.q[first + i] = hand.motor_state[i].q;
    state.dq[first + i] = hand.motor_state[i].dq;
    state.tau[first + i] = hand.motor_state[i].tau_est;
  }
  (side == Hand::kLeft ? state.left_hand_t_ns : state.right_hand_t_ns) = t_ns;
}

int mark_unheard_hands(RobotState& state, int64_t stale_after_ns) {
  int marked = 0;
  for (int h = 0; h < 2; ++h) {
    const int64_t t = h == 0 ? state.left_hand_t_ns : state.right_hand_t_ns;
    if (t != 0 && state.receive_t_ns - t <= stale_after_ns) continue;
    const int first = h == 0 ? kFirstLeftHand : kFirstRightHand;
    for (int i = 0; i < kHandJoints; ++i)
      state.q[first + i] = state.dq[first + i] = state.tau[first + i] =
          std::numeric_limits<double>::quiet_NaN();
    marked |= 1 << h;
  }
  return marked;
}

std::optional<std::string> check_low_state(const LowState& low) {
  for (int i = 0; i < kBodyJoints; ++i)
    if (auto e = check_motor_state(low.motor_state[i], i)) return e;
  return check_imu(low.imu_state, "imu_state");
}

std::optional<std::string> check_hand_state(const HandState& hand) {
  if (hand.motor_state.size() != kHandJoints)
    return "motor_state has " + std::to_string(hand.motor_state.size()) + " motors, expected 7";
  for (int i = 0; i < kHandJoints; ++i)
    if (auto e = check_motor_state(hand.motor_state[i], i)) return e;
  return check_imu(hand.imu_state, "imu_state");
}

std::optional<std::string> check_low_command(const LowCommand& cmd) {
  for (int i = 0; i < kMotorSlots; ++i)
    if (auto e = check_motor_command(cmd.motor_cmd[i], i)) return e;
  return std::nullopt;
}

std::optional<std::string> check_hand_command(const HandCommand& cmd) {
  if (cmd.motor_cmd.size() != kHandJoints)
    return "motor_cmd has " + std::to_string(cmd.motor_cmd.size()) + " motors, expected 7";
  for (int i = 0; i < kHandJoints; ++i)
    if (auto e = check_motor_command(cmd.motor_cmd[i], i)) return e;
  return std::nullopt;
}

}  // namespace omnidp::robot
