#pragma once
// Plain C++ mirrors of the unitree_hg wire messages (robot/idl/unitree_hg.idl) and of ROS 2
// PointCloud2. Everything outside robot/ uses these, never the generated DDS types.
// Zero-initialised like the C structs unitree_sdk2 sends.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "omnidp/g1_layout.hpp"

namespace omnidp::robot {

inline constexpr int kMotorSlots = 35;                  // motor arrays on the wire
inline constexpr int kBodyJoints = g1::kNumBodyJoints;  // used body slots, unitree_sdk2 order
inline constexpr int kHandJoints = g1::kNumHandJoints;  // Dex3-1 motors per hand
inline constexpr int kArmSdkWeightSlot = 29;  // rt/arm_sdk: motor_cmd[29].q = blend weight 0..1

struct MotorCommand {
  uint8_t mode = 0;  // body: 1 enable, 0 disable; Dex3: id | status << 4 | timeout << 7
  float q = 0;       // target position [rad]
  float dq = 0;      // target velocity [rad/s]
  float tau = 0;     // feed-forward torque [N·m]
  float kp = 0;      // position gain [N·m/rad]
  float kd = 0;      // velocity gain [N·m·s/rad]
  uint32_t reserve = 0;
  bool operator==(const MotorCommand&) const = default;
};

struct MotorState {
  uint8_t mode = 0;
  float q = 0;                           // [rad]
  float dq = 0;                          // [rad/s]
  float ddq = 0;                         // [rad/s²]
  float tau_est = 0;                     // [N·m]
  std::array<int16_t, 2> temperature{};  // [°C]
  float vol = 0;                         // [V]
  std::array<uint32_t, 2> sensor{};
  uint32_t motorstate = 0;
  std::array<uint32_t, 4> reserve{};
  bool operator==(const MotorState&) const = default;
};

struct ImuState {
  std::array<float, 4> quaternion{};     // w, x, y, z
  std::array<float, 3> gyroscope{};      // [rad/s]
  std::array<float, 3> accelerometer{};  // [m/s²]
  std::array<float, 3> rpy{};            // [rad]
  int16_t temperature = 0;
  bool operator==(const ImuState&) const = default;
};

/// LowCmd_ on rt/lowcmd and rt/arm_sdk.
struct LowCommand {
  uint8_t mode_pr = 0;       // 0: ankle/waist pitch-roll joints, 1: A/B motors
  uint8_t mode_machine = 0;  // copy of the robot's LowState mode_machine
  std::array<MotorCommand, kMotorSlots> motor_cmd{};
  std::array<uint32_t, 4> reserve{};
  uint32_t crc = 0;
  bool operator==(const LowCommand&) const = default;
};

/// LowState_ on rt/lowstate (about 500 Hz).
struct LowState {
  std::array<uint32_t, 2> version{};
  uint8_t mode_pr = 0;
  uint8_t mode_machine = 0;  // robot type; 0 in some simulators
  uint32_t tick = 0;
  ImuState imu_state;
  std::array<MotorState, kMotorSlots> motor_state{};
  std::array<uint8_t, 40> wireless_remote{};
  std::array<uint32_t, 4> reserve{};
  uint32_t crc = 0;
  bool operator==(const LowState&) const = default;
};

struct PressSensorState {
  std::array<float, 12> pressure{};
  std::array<float, 12> temperature{};
  uint32_t lost = 0;
  uint32_t reserve = 0;
  bool operator==(const PressSensorState&) const = default;
};

/// HandCmd_ on rt/dex3/{left,right}/cmd (no CRC).
struct HandCommand {
  std::vector<MotorCommand> motor_cmd;  // 7 for Dex3-1
  std::array<uint32_t, 4> reserve{};
  bool operator==(const HandCommand&) const = default;
};

/// HandState_ on rt/dex3/{left,right}/state (no CRC).
struct HandState {
  std::vector<MotorState> motor_state;  // 7 for Dex3-1
  std::vector<PressSensorState> press_sensor_state;
  ImuState imu_state;
  float power_v = 0, power_a = 0, system_v = 0, device_v = 0;
  std::array<uint32_t, 2> error{};
  std::array<uint32_t, 2> reserve{};
  bool operator==(const HandState&) const = default;
};

/// sensor_msgs/PointField.
struct PointField {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;  // 1 INT8 .. 7 FLOAT32, 8 FLOAT64
  uint32_t count = 1;
  bool operator==(const PointField&) const = default;
};

/// sensor_msgs/PointCloud2 as carried on raw DDS (rt/livox/lidar).
struct PointCloud2 {
  int32_t stamp_sec = 0;
  uint32_t stamp_nanosec = 0;
  std::string frame_id;
  uint32_t height = 1;
  uint32_t width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  uint32_t point_step = 0;
  uint32_t row_step = 0;
  std::vector<uint8_t> data;
  bool is_dense = true;
  bool operator==(const PointCloud2&) const = default;
};

/// Our locomotion command message on rt/omnidp/loco_cmd.
struct LocoCommandMessage {
  int64_t t_ns = 0;   // send time [UNIX ns]
  double vx = 0;      // [m/s]
  double vy = 0;      // [m/s]
  double dyaw = 0;    // [rad/s]
  double height = 0;  // [m]
  bool operator==(const LocoCommandMessage&) const = default;
};

/// unitree_api Request_ on rt/api/<service>/request (Unitree's RPC services, e.g. the G1's
/// locomotion service "sport").
struct ApiRequest {
  int64_t id = 0;         // identity.id: unique per request (unitree_sdk2: a monotonic clock)
  int64_t api_id = 0;     // identity.api_id, e.g. 7105 SetVelocity
  int64_t lease_id = 0;   // lease.id; 0 = none
  int32_t priority = 0;   // policy.priority
  bool noreply = false;   // policy.noreply: the server does not answer
  std::string parameter;  // JSON
  std::vector<uint8_t> binary;
  bool operator==(const ApiRequest&) const = default;
};

/// unitree_api Response_ on rt/api/<service>/response; every client reads every response and
/// keeps those whose id it sent.
struct ApiResponse {
  int64_t id = 0;      // identity.id of the request answered
  int64_t api_id = 0;  // identity.api_id of the request answered
  int32_t code = 0;    // status.code: 0 success, else an error code (robot/loco_api.hpp)
  std::string data;    // JSON
  std::vector<uint8_t> binary;
  bool operator==(const ApiResponse&) const = default;
};

}  // namespace omnidp::robot
