#pragma once
// The operator's session: XR source -> TeleopController -> RobotLink, a control step as each XR
// frame arrives and on a clock when none comes, with the recorder and episode control (XR
// buttons, keyboard, command line) on top.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "omnidp/recorder/recorder.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/teleop/teleop_controller.hpp"
#include "omnidp/xr/xr_trace.hpp"

namespace omnidp::session {

struct SessionOptions {
  // A control step runs as each new XR frame arrives (the command rate follows the headset,
  // 72-90 Hz); the clock runs one when no frame has come for xr_frame_wait_s since the last
  // step, and at rate_hz while none comes (before the headset streams, ramps, holds, staleness,
  // the loco keep-alive). step_on_xr_frame = false: a fixed rate_hz loop, a frame waiting for
  // the next tick.
  double rate_hz = 100.0;  // the clock's step rate [Hz]
  bool step_on_xr_frame = true;
  double xr_frame_wait_s = 0.025;  // [s], 0..1 (at least 1 / rate_hz is waited)
  teleop::TeleopOptions teleop;
  robot::RobotLinkOptions link;  // where the robot is (domain 1 on lo: the simulator)
  std::optional<std::filesystem::path> save_xr_trace;  // save the XR session here
  bool auto_start = false;            // start an episode as soon as the robot is driven
  double episode_duration_s = 0;      // > 0: save each episode after this long
  int episode_duration_success = -1;  // the label of episodes saved that way
  bool quit_when_source_ends = true;  // a replayed trace ended: ramp down and end
  int max_episodes = 0;               // > 0: end the session after this many saved
  double robot_wait_s = 5.0;          // give up when no robot state comes in this long
  void validate() const;
};

/// Episode and session control, from any thread (keyboard, signals, tests).
enum class Command { kStart, kSaveSuccess, kSaveFailure, kSaveUnlabelled, kDiscard, kQuit };

/// Percentiles over the last ~10 s of control steps [ms].
struct LatencyStats {
  double xr_age_p50 = 0, xr_age_p99 = 0;          // XR sample age when the step began
  double ik_p50 = 0, ik_p99 = 0;                  // both arms' IK
  double publish_p50 = 0, publish_p99 = 0;        // writing the commands to DDS
  double xr_to_wire_p50 = 0, xr_to_wire_p99 = 0;  // XR sample receipt -> last command written
  double loop_hz = 0;                             // control steps in the last second (0: stopped)
  double loop_hz_average = 0;                     // since the loop began
};

struct SessionStatus {
  robot::FilterPhase phase = robot::FilterPhase::kIdle;
  bool xr_fresh = false, deadman = false;
  std::array<bool, 2> engaged{};
  bool robot_ok = false;  // fresh robot state
  LatencyStats latency;
  uint64_t steps = 0, overruns = 0;  // overruns: steps that took longer than 1/rate
  uint64_t steps_on_xr_frame = 0;    // steps run as an XR frame arrived (the rest: the clock)
  uint64_t steps_ik_ok = 0;          // steps whose both arms' IK converged and reached (ik_ok)
  uint64_t implausible_steps = 0;    // steps holding an arm on an implausible XR pose
  int episodes_saved = 0, episodes_discarded = 0;
  int episodes_failed = 0;           // could not be finalized (a .partial stays)
  int other_command_writers = 0;     // other programs' writers on rt/arm_sdk + rt/lowcmd
  recorder::RecorderStats recorder;  // recording == false without a recorder
  std::string last_save;             // the last save's summary line ("" none yet)
};

/// One published step, for benchmarks: the XR frame's receipt time and when publishing ended.
struct StepReport {
  int64_t xr_t_ns = 0;        // receipt of the XR frame used; 0: none
  bool xr_fresh = false;      // it was younger than the XR timeout (steered the robot)
  int64_t step_start_ns = 0;  // host clock when the step began
  int64_t published_ns = 0;   // host clock after the last command was written
  bool on_xr_frame = false;   // the step ran because this frame arrived (else: the clock)
};

class TeleopSession {
 public:
  /// `recorder` may be null (drive only: episode commands are refused with a message).
  TeleopSession(const SessionOptions& options, xr::XrSource& source, recorder::Recorder* recorder);
  ~TeleopSession();
  TeleopSession(const TeleopSession&) = delete;
  TeleopSession& operator=(const TeleopSession&) = delete;

  /// Runs the loop until `stop`, Command::kQuit or the end of a replayed trace; then ramps the
  /// arms down and saves an open episode (unlabelled). Throws if the robot never answers.
  void run(const std::atomic<bool>& stop);
  void post(Command command);
  SessionStatus status() const;
  /// Paths of the episodes saved so far.
  std::vector<std::filesystem::path> saved() const;
  /// One line per event worth telling the operator (episode started/saved, warnings).
  void on_message(std::function<void(const std::string&)> callback);
  void on_step(std::function<void(const StepReport&)> callback);
  /// Called on the control thread after each step is on the wire, with the step and the
  /// measured state it used (the operator's view). It must return at once. Replacing it
  /// (nullptr: none) waits for a call in progress.
  void on_control(
      std::function<void(const teleop::TeleopStep&, const robot::RobotState&)> callback);
  robot::RobotLink& link();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Name of a command as typed at the keyboard: s y n u d q (docs/teleop.md).
std::optional<Command> command_for_key(char key);

}  // namespace omnidp::session
