#pragma once
// Plays a recorded episode back on the robot (or the simulator), safely: waits for fresh state,
// ramps from the current pose, clamps (robot::CommandFilter), aborts and holds on stale state,
// large tracking error or a stop request; reports per-joint tracking error.

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "omnidp/robot/command_filter.hpp"
#include "omnidp/robot/robot_link.hpp"

namespace omnidp::replay {

enum class ReplaySource { kRawCommand, kAction };  // /raw/command (own rate) or /action (10 Hz)

/// What will be played: upper-body targets and the loco command against episode time.
struct Timeline {
  std::vector<int64_t> t_ns;                                // from the episode start, increasing
  std::vector<std::array<double, robot::kNumUpperBody>> q;  // targets of joints 15..42 [rad]
  std::vector<robot::LocoCommand> loco;                     // vx, vy, dyaw, height
  int64_t duration_ns() const { return t_ns.empty() ? 0 : t_ns.back(); }
  /// Targets at episode time t (linear between rows, held outside); loco: the row in force.
  void at(int64_t t, std::array<double, robot::kNumUpperBody>& q_out,
          robot::LocoCommand& loco_out) const;
};

/// Reads the timeline of an episode between from_s and to_s (to_s <= 0: the end).
/// Throws (dataset errors name the file) when the episode has nothing to play.
Timeline load_timeline(const std::filesystem::path& episode, ReplaySource source, double from_s = 0,
                       double to_s = 0);

struct ReplayOptions {
  double speed = 1.0;                   // episode seconds per wall second
  double rate_hz = 100.0;               // command rate
  robot::CommandFilterOptions filter;   // ramp_up_s: from the current pose to the first target
  double max_tracking_error_rad = 0.5;  // abort when an arm joint trails its target by more ...
  double tracking_error_time_s = 0.3;   // ... for this long
  int64_t stale_after_ns = 100'000'000;
  double robot_wait_s = 5.0;
  double hold_s = 1.0;          // after an abort: hold this long, then ramp the weight down
  bool send_loco = true;        // the lower body follows the recorded loco command
  robot::UpperBodyGains gains;  // PD gains sent with the arm and hand targets
  // With the targets, the torque that holds the arms against gravity there, as the teleop
  // session sends it (TeleopOptions::gravity_feedforward): the targets were recorded so.
  bool gravity_feedforward = true;
  void validate() const;
};

struct JointError {
  std::string name;
  double rms_rad = 0, max_rad = 0;
};

struct ReplayReport {
  bool completed = false;    // played to the end
  std::string abort_reason;  // empty when completed
  double played_s = 0;       // episode time reached
  uint64_t commands_sent = 0;
  uint64_t clamped = 0;            // values the filter limited (URDF range or velocity cap)
  std::vector<JointError> joints;  // 28: joints 15..42, commanded vs measured while playing
};

/// Runs the replay on `link` until the end, an abort, or `stop`. Blocks.
ReplayReport run_replay(robot::RobotLink& link, const Timeline& timeline,
                        const ReplayOptions& options, const std::atomic<bool>& stop);

enum class SourceStatus { kPlay, kFinished, kAbort };

/// Where targets come from while playing: called at every control step with the time since the
/// ramp-in ended (scaled by options.speed; 0 during the ramp-in) and the latest state; fills q and
/// loco. kFinished ends normally; kAbort (with `why`) holds and hands back like any abort.
using TargetSource = std::function<SourceStatus(int64_t play_ns, const robot::RobotState& state,
                                                std::array<double, robot::kNumUpperBody>& q,
                                                robot::LocoCommand& loco, std::string& why)>;

/// The same safety layer around any source of targets (a policy closing the loop, a replay).
ReplayReport run_targets(robot::RobotLink& link, const TargetSource& source,
                         const ReplayOptions& options, const std::atomic<bool>& stop);

}  // namespace omnidp::replay
