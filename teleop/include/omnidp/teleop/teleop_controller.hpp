#pragma once
// One teleop control step (no I/O): XR sample + measured robot state -> filtered arm and hand
// targets, the locomotion command and the row the episode stores in /raw/teleop.
//   XR -> ArmMapping (clutch) -> ArmIk (Ipopt) ┐
//   XR -> HandMapping ─────────────────────────┼-> CommandFilter -> UpperBodyCommand
//   XR -> LocoMapping (dead-man) ──────────────┴-> LocoCommand

#include <array>
#include <memory>
#include <optional>

#include "omnidp/dataset/samples.hpp"
#include "omnidp/robot/command_filter.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/teleop/arm_ik.hpp"
#include "omnidp/teleop/arm_mapping.hpp"
#include "omnidp/teleop/hand_mapping.hpp"
#include "omnidp/teleop/loco_mapping.hpp"
#include "omnidp/xr/xr_types.hpp"

namespace omnidp::teleop {

/// The G1's ready pose (docs/teleop.md): left, right arm in ArmVector order (shoulder pitch, roll,
/// yaw, elbow, wrist roll, pitch, yaw) [rad]. The upper arms swing 0.3 rad forward and 0.15 rad
/// out, the elbows bend 0.5 rad past the zero pose's right angle (forearms raised), and the wrists
/// pitch 0.8 rad down so the hands stay level (the three pitches sum to zero); roll mirrored.
/// From here the hands reach forward, down and across with their orientation kept, which the zero
/// pose (upper arms hanging straight, the elbow at its lowest) cannot.
std::array<robot::ArmVector, 2> g1_ready_pose();

struct TeleopOptions {
  // Where the arms go before the operator engages: start() ramps them from the measured pose to
  // this one and calibrates the wrists' neutral targets there, and each arm's IK is pulled toward
  // it (its q_rest). Unset: the arms stay where they are measured, the IK's q_rest is ik.q_rest.
  std::optional<std::array<robot::ArmVector, 2>> ready_pose = g1_ready_pose();
  ArmMappingOptions arm;
  ArmIkOptions ik;
  LocoMappingOptions loco;
  robot::CommandFilterOptions filter;
  TrackingGateOptions tracking;         // implausible poses count as tracking lost
  int64_t xr_timeout_ns = 200'000'000;  // an older XR sample counts as lost: hold, stop walking
  robot::UpperBodyGains gains;          // PD gains sent with the arm and hand targets
  // The arms' feed-forward torque: what holds them against gravity at the targets sent
  // (robot::gravity_torques, the rest of the body as measured), as xr_teleoperate sends it
  // (teleop/robot_control/robot_arm_ik.py, pin.rnea at the IK solution; d1510db). Without it the
  // PD alone leaves the arms sagging under their weight (0.03-0.08 rad at kp 80).
  bool gravity_feedforward = true;
  void validate() const;
};

/// What one step produced.
struct TeleopStep {
  robot::UpperBodyCommand command;    // filtered: send it
  robot::LocoCommand loco;            // send it
  dataset::TeleopSample sample;       // /raw/teleop row (latency_ns[2] is the caller's)
  bool xr_fresh = false;              // an XR sample younger than xr_timeout_ns was used
  bool deadman = false;               // a grip is held on a fresh sample
  std::array<bool, 2> engaged{};      // left, right clutch
  std::array<bool, 2> implausible{};  // left, right pose rejected by the tracking gate (held)
  std::array<IkResult, 2> ik;         // this step's solves (held results when not solved)
  robot::FilterPhase phase = robot::FilterPhase::kIdle;
};

/// Owns the mappings, both IK solvers and the command filter. Not thread-safe (Ipopt).
class TeleopController {
 public:
  explicit TeleopController(const robot::RobotModel& model, const TeleopOptions& options = {});
  ~TeleopController();
  TeleopController(const TeleopController&) = delete;
  TeleopController& operator=(const TeleopController&) = delete;

  /// Takes over from the measured pose: the filter's ramp-up blends the arms from there to the
  /// ready pose (or holds them where measured without one), where both wrists' neutral targets
  /// are calibrated and the IK is seeded.
  /// `steady_ns` is a monotonic clock: ramps and rate limits must not jump with the wall clock.
  void start(const robot::RobotState& measured, int64_t steady_ns);
  /// Begins the ramp-down (targets held, blend weight to 0).
  void stop(int64_t steady_ns);
  /// One step. `t_ns` (host clock, like the XR frame's receipt time) judges the XR
  /// frame's age and stamps the teleop row; `steady_ns` paces the filter. `xr` may be null or
  /// stale (then arms and hands hold, walking stops).
  TeleopStep step(const xr::XrFrame* xr, const robot::RobotState& measured, int64_t t_ns,
                  int64_t steady_ns);
  /// The same with one clock for both (tests).
  TeleopStep step(const xr::XrFrame* xr, const robot::RobotState& measured, int64_t t_ns) {
    return step(xr, measured, t_ns, t_ns);
  }
  /// After stop(): the ramp-down is over, nothing more needs to be sent.
  bool finished() const;
  robot::FilterPhase phase() const;
  const TeleopOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Episode control from the left controller (edges of button presses, debounced).
enum class EpisodeEvent { kNone, kStartOrSave, kSaveFailure, kDiscard };

/// X (left lower): start an episode, or save it as a success while one is recording.
/// Y (left upper): save as a failure. Left thumbstick click: discard.
class EpisodeButtons {
 public:
  explicit EpisodeButtons(int64_t debounce_ns = 300'000'000) : debounce_ns_(debounce_ns) {}
  EpisodeEvent update(const xr::XrFrame& frame);

 private:
  int64_t debounce_ns_;
  int64_t last_event_ns_ = INT64_MIN / 2;
  bool x_ = false, y_ = false, click_ = false;
};

/// A pose as the episode stores it: x, y, z, qw, qx, qy, qz.
dataset::Pose7 to_pose7(const Eigen::Isometry3d& pose);

}  // namespace omnidp::teleop
