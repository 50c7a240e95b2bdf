#pragma once
// The robot as the rest of omnidp sees it: 43-joint state in, arm/hand targets and the
// locomotion command out. No DDS types past this header.

#include <array>
#include <limits>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/robot/robot_state.hpp"

namespace omnidp::robot {

inline constexpr int kNumUpperBody = 28;  // joints 15..42: 14 arm, then 14 hand
inline constexpr int kFirstUpperBodyJoint = 15;

/// Where arm targets go: rt/arm_sdk while a locomotion controller owns the legs (blend weight
/// in motor slot 29), or rt/lowcmd in low-level mode (only the upper-body slots are enabled).
enum class ArmTopic { kArmSdk, kLowCmd };

struct RobotLinkOptions {
  DdsOptions dds;
  ArmTopic arm_topic = ArmTopic::kArmSdk;
  int64_t stale_after_ns = 100'000'000;  // a stream older than this is stale [ns]
  bool observe_commands = false;  // also deliver the commands on the wire (any sender)
};

/// Targets of joints 15..42 (episode order): left arm, right arm, left hand, right hand.
struct UpperBodyCommand {
  std::array<double, kNumUpperBody> q{};    // [rad]
  std::array<double, kNumUpperBody> dq{};   // [rad/s]
  std::array<double, kNumUpperBody> tau{};  // [N·m]
  std::array<double, kNumUpperBody> kp{};   // [N·m/rad]
  std::array<double, kNumUpperBody> kd{};   // [N·m·s/rad]
  double arm_sdk_weight = 1.0;              // rt/arm_sdk blend 0 (controller) .. 1 (us)
};

/// Locomotion command for the lower-body controller.
struct LocoCommand {
  double vx = 0;      // [m/s]
  double vy = 0;      // [m/s]
  double dyaw = 0;    // [rad/s]
  double height = 0;  // [m]
};

/// The command in force as seen on the wire (ours or another program's).
struct ObservedCommand {
  int64_t t_ns = 0;                              // receipt [ns]
  std::array<double, kNumUpperBody> q_target{};  // joints 15..42 [rad]
  std::array<double, 4> loco{};                  // vx, vy, dyaw, height
  double arm_weight = std::numeric_limits<double>::quiet_NaN();  // of the arm message in force:
                                                 // rt/arm_sdk's motor_cmd[29].q, 1 for rt/lowcmd;
                                                 // NaN before the first arm message
};

struct Staleness {
  bool body = true;        // no rt/lowstate within stale_after_ns (or never)
  bool left_hand = true;
  bool right_hand = true;
  bool any() const { return body || left_hand || right_hand; }
};

/// Writers of other participants on the arm command topics: another program commanding the
/// robot, which would fight ours.
struct OtherCommandWriters {
  int arm_sdk = 0;  // on rt/arm_sdk
  int lowcmd = 0;   // on rt/lowcmd
  int total() const { return arm_sdk + lowcmd; }
  std::string describe() const;  // "1 on rt/arm_sdk, 0 on rt/lowcmd"
};

class RobotLink {
 public:
  /// Joins the DDS domain and subscribes to the robot's state topics. Throws DdsError.
  explicit RobotLink(const RobotLinkOptions& options);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Latest state; nullopt before the first valid rt/lowstate.
  std::optional<RobotState> state() const;
  /// Called on a DDS thread at every valid rt/lowstate, with the latest hand states merged in.
  void on_state(std::function<void(const RobotState&)> callback);
  /// Called on a DDS thread with the command in force (needs observe_commands): at every arm
  /// message (rt/arm_sdk, rt/lowcmd); at hand and loco messages only while no arm message came
  /// for 50 ms, so a teleop step (hands, loco, then arms) is one call.
  void on_command(std::function<void(const ObservedCommand&)> callback);
  Staleness staleness(int64_t now_ns) const;

  /// Sends arm targets (rt/arm_sdk or rt/lowcmd, CRC set, mode_machine copied from the robot)
  /// and both hands' targets. Returns false, sending nothing, for non-finite values, negative
  /// gains or a blend weight outside [0, 1].
  bool send(const UpperBodyCommand& command);
  /// Sends the locomotion command on rt/omnidp/loco_cmd; false for non-finite values.
  /// Send it before the upper-body command of the same step (see on_command).
  bool send(const LocoCommand& command);

  /// Other participants' writers on rt/arm_sdk and rt/lowcmd, as discovery knows them now.
  OtherCommandWriters other_command_writers() const;

  const char* arm_topic_name() const;
  TopicStats stats(const std::string& topic) const;
  DdsWire& wire();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::robot
