#pragma once
// The robot as the rest of omnidp sees it: 43-joint state in, arm/hand targets and the
// locomotion command out. No DDS types past this header.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/robot/robot_state.hpp"

namespace omnidp::robot {

// Joints 15..42: 14 arm, then 14 hand (omnidp/g1_layout.hpp).
using g1::kFirstUpperBodyJoint;
using g1::kNumArmTargets;
using g1::kNumUpperBody;

/// Where arm targets go: rt/arm_sdk while a locomotion controller owns the legs (blend weight
/// in motor slot 29), or rt/lowcmd in low-level mode (only the upper-body slots are enabled).
enum class ArmTopic { kArmSdk, kLowCmd };

/// Where the locomotion command goes: the G1's own locomotion service (unitree_sdk2's
/// LocoClient RPC, "sport": SetVelocity with a short duration as a keep-alive, SetStandHeight
/// when the height changes), or our rt/omnidp/loco_cmd topic for a lower-body policy of one's
/// own (HOMIE-style; docs/dds.md).
enum class LocoOutput { kUnitree, kTopic };

struct RobotLinkOptions {
  DdsOptions dds;
  ArmTopic arm_topic = ArmTopic::kArmSdk;
  LocoOutput loco_output = LocoOutput::kUnitree;
  double loco_velocity_duration_s = 0.3;  // SetVelocity duration: the robot stops by itself
                                          // this long after the last command [s]
  double loco_keepalive_s = 0.1;          // SetVelocity resent at least this often while moving
  double loco_timeout_s = 1.0;            // an unanswered loco request fails after this
  // rt/arm_sdk carries the waist (slots 12..14) too, and the G1 applies those slots by the same
  // weight: left at kp 0 the waist would go limp. They hold the waist where it was measured at
  // the first send (0 before any state), at the gains Unitree's own arm example gives it
  // (unitree_sdk2 example/g1/high_level/g1_arm7_sdk_dds_example.cpp, 21d0a3b: kp 60, kd 1.5;
  // xr_teleoperate's 300 / 3 rings in the simulator, whose waist has no motor friction).
  double waist_kp = 60.0, waist_kd = 1.5;
  // With the waist's hold, the torque that holds the upper body's weight at the measured pose
  // (gravity_torques), as the arms get theirs (TeleopOptions::gravity_feedforward): rt/arm_sdk
  // slots are applied alike. Without it the waist pitches forward ~0.2 rad under the arms.
  bool waist_gravity_feedforward = true;
  int64_t stale_after_ns = 100'000'000;  // a stream older than this is stale [ns]
  bool observe_commands = false;         // also deliver the commands on the wire (any sender)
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

/// PD gains sent with upper-body targets: the arms' (command slots 0..13, joints 15..28) and the
/// hands' (slots 14..27, joints 29..42).
struct UpperBodyGains {
  double arm_kp = 80, arm_kd = 3;     // [N·m/rad, N·m·s/rad]
  double hand_kp = 2, hand_kd = 0.1;  // [N·m/rad, N·m·s/rad]
  /// Throws std::invalid_argument unless every gain is finite and >= 0.
  void validate() const;
};

/// Sets command.kp and command.kd from the gains, arm gains for the arm slots, hand gains for
/// the hand slots.
void set_gains(UpperBodyCommand& command, const UpperBodyGains& gains);

/// Sets command.tau of the arm slots to what holds the arms against gravity at command.q, the
/// rest of the body at `measured_q` (episode order; a NaN joint counts as 0): gravity_torques,
/// as xr_teleoperate sends it (robot_model.hpp). `data` is the workspace. The hand slots are
/// left alone. `model` has the G1's kNumJoints joints in episode order (RobotModel::g1());
/// gravity_torques refuses another size (std::invalid_argument).
void set_gravity_feedforward(UpperBodyCommand& command, const RobotModel& model,
                             const std::array<double, kNumJoints>& measured_q,
                             KinematicsData& data);

/// Locomotion command for the lower-body controller (vx, vy [m/s], dyaw [rad/s], height [m]).
using g1::LocoCommand;

/// The command in force as seen on the wire (ours or another program's).
struct ObservedCommand {
  int64_t t_ns = 0;                              // receipt [ns]
  std::array<double, kNumUpperBody> q_target{};  // joints 15..42 [rad]
  /// vx, vy, dyaw, height, from rt/omnidp/loco_cmd or the loco service's requests (SetVelocity:
  /// zero once its duration has passed; SetStandHeight). The height is NaN until one was sent.
  LocoCommand loco;
  /// Every joint told (episode order: body 0..28 — waist and legs too —, hands 29..42), in
  /// force; NaN for a joint never commanded.
  std::array<double, kNumJoints> q_target_all = unheard_joints();
  /// 1 for the joints set by a message since the previous call (rt/arm_sdk: 12..28, whatever
  /// each motor's mode, as the G1 applies them; rt/lowcmd: the slots with mode 1; hands: 7).
  std::array<uint8_t, kNumJoints> set_mask{};
  double arm_weight =
      std::numeric_limits<double>::quiet_NaN();  // of the arm message in force:
                                                 // rt/arm_sdk's motor_cmd[29].q, 1 for rt/lowcmd;
                                                 // NaN before the first arm message
};

struct Staleness {
  bool body = true;  // no rt/lowstate within stale_after_ns (or never)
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
  /// Waits for a state at most max_age_ns old (its t_ns against host_time_ns()), up to
  /// timeout_s. Returns it; nullopt when `stop` was set first. Throws std::runtime_error naming
  /// rt/lowstate and the DDS domain after timeout_s.
  std::optional<RobotState> wait_for_state(double timeout_s, int64_t max_age_ns,
                                           const std::atomic<bool>& stop) const;

  /// Sends arm targets (rt/arm_sdk or rt/lowcmd, CRC set, mode_machine copied from the robot)
  /// and both hands' targets. Returns false, sending nothing, for non-finite values, negative
  /// gains or a blend weight outside [0, 1].
  bool send(const UpperBodyCommand& command);
  /// Creates the writers send() uses (the arm topic, both hands' rt/dex3/*/cmd, and
  /// rt/omnidp/loco_cmd with the topic output) without sending: a reader — a recorder's — then
  /// matches them while the robot is awaited, instead of missing the first commands while it
  /// discovers a writer made at the first send.
  void advertise_commands();
  /// The topics send() writes on: the arm topic, both hands' rt/dex3/*/cmd, and
  /// rt/omnidp/loco_cmd or the locomotion service's request topic (what a recorder must hear).
  std::vector<std::string> command_topics() const;
  /// Sends the locomotion command (options.loco_output); false for non-finite values or a
  /// failed write. Send it before the upper-body command of the same step (see on_command).
  /// Locomotion service: the velocity goes out when it changes (at most every 20 ms), at once
  /// when it becomes zero, and every loco_keepalive_s while non-zero; a NaN height (never
  /// commanded) leaves the robot's own. The height goes out when it changes (by > 5 mm, at
  /// most every 0.2 s) from the first one given, which is taken for the robot's own (the
  /// teleop's loco map starts at its default) — unless commands without a height came first
  /// (a replay's or a policy's): then the first height is a command and goes out at once. A
  /// height whose request the service does not answer within loco_timeout_s (lost on the way,
  /// or sent before the service discovered us) goes out again with the next command.
  /// The topic output sends the height as given (NaN: the lower body keeps its own).
  bool send(const LocoCommand& command);
  /// Refused or unanswered loco requests since the last call, one line each (the same failure
  /// at most once per 5 s, with a count); empty with the topic output.
  std::vector<std::string> take_loco_problems();
  /// Asks the locomotion service its FSM id (blocking, up to loco_timeout_s): nullopt when it
  /// answers with a walking mode (or the topic output is used), else what is wrong, one line.
  std::optional<std::string> check_loco_service();

  /// Other participants' writers on rt/arm_sdk and rt/lowcmd, as discovery knows them now.
  OtherCommandWriters other_command_writers() const;

  /// Called on a DDS thread with every sensor_msgs/PointCloud2 on `topic` (a LiDAR driver
  /// publishing on raw DDS) and its receipt time [host ns].
  void on_point_cloud(const std::string& topic,
                      std::function<void(const PointCloud2&, int64_t receipt_ns)> callback);

  const char* arm_topic_name() const;
  TopicStats stats(const std::string& topic) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Looks at RobotLink::other_command_writers() every interval_ns (discovery changes slowly, and
/// the look takes a lock in DDS): poll() returns what it saw when a look was due, else nullopt.
class OtherWriterWatch {
 public:
  explicit OtherWriterWatch(int64_t interval_ns = 500'000'000) : interval_ns_(interval_ns) {}
  /// mono_ns: monotonic_ns() now.
  std::optional<OtherCommandWriters> poll(const RobotLink& link, int64_t mono_ns);

 private:
  int64_t interval_ns_;
  int64_t next_ns_ = std::numeric_limits<int64_t>::min();
};

}  // namespace omnidp::robot
