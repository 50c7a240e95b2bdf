#pragma once
// The policy closing the loop on a robot (or the simulator): prepared LiDAR frames and the
// joint state in, a new action chunk for every new frame (on its own thread), the chunk's rows
// executed at 10 Hz — linear between rows, cross-faded from the previous chunk — through the
// replay safety layer (replay::run_targets: ramps, limits, the velocity cap, aborts that hold
// the arms and then hand them back).
//
// Frames: what lidar::prepare_frame gives (cropped, uniformly sampled), in the LiDAR's own frame
// [m]; the runner keeps the first PolicyConfig::points of each (a uniform sample too) and a
// window of PolicyConfig::frames, oldest first. A gap of more than window_gap_ns between frames
// starts a new window (old and new frames are not one sequence). Times: host clock [UNIX ns]
// (omnidp/clock.hpp).
//
// Actions: a policy of action_layout "upper" gives the 28 upper-body targets; one of
// "upper,loco_velocity,loco_height" (PolicyConfig::action_loco) 5 more columns, vx, vy [m/s],
// dyaw [rad/s], height [m] and whether a height is commanded (> 0.5: the height is sent; else
// the robot keeps its own), which become the loco command of each step.

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "omnidp/inference/policy.hpp"
#include "omnidp/replay/replay.hpp"

namespace omnidp::inference {

struct PolicyRunnerOptions {
  double duration_s = 0;         // run this long after the ramp-in [s]; 0: until stopped
  int execute_steps = 8;         // rows of a chunk executed (10 Hz) before the next takes over
  double chunk_timeout_s = 0.5;  // abort when the newest chunk's frame is older than this [s]
  double first_chunk_s = 5.0;    // abort when no chunk has come this long after the start [s]
  double crossfade_s = 0.2;      // a new chunk takes over from the previous one over this [s]
  int64_t frame_period_ns = 100'000'000;  // chunk rows are at the LiDAR rate [ns]
  int64_t window_gap_ns = 300'000'000;    // frames further apart start a new window [ns]
  uint64_t seed = 1;                      // the sampler's noise
  /// Sent to the lower body at every step by a policy without loco columns (and by one with
  /// them before its first chunk, and as the height while its flag says none is commanded):
  /// stand still, the robot's own height (NaN), as the demonstrations without a height command
  /// were recorded.
  robot::LocoCommand loco{0, 0, 0, std::numeric_limits<double>::quiet_NaN()};
  /// A policy with loco columns: its |vx|, |vy| [m/s], |dyaw| [rad/s] are capped here (the
  /// teleop's loco map's caps, teleop::LocoMappingOptions).
  std::array<double, 3> loco_velocity_max{0.5, 0.3, 0.6};
  replay::ReplayOptions replay;  // rates, filter (ramps, caps), aborts
  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

struct PolicyRunReport {
  replay::ReplayReport replay;  // completed / abort reason, commands, clamps, tracking
  std::vector<double> step_ms;  // time of each policy step (one chunk) [ms], in order
  uint64_t frames = 0;          // frames pushed
};

/// One closed-loop run of `policy` on `link`. Thread-safe: push_frame from any thread (a LiDAR
/// receive thread) while run() blocks on another.
class PolicyRunner {
 public:
  /// Throws std::runtime_error when the policy's sizes are not those of the G1 (43-D state,
  /// 28-D action) or its frames / points / horizon cannot be run. `policy` and `link` must
  /// outlive the runner.
  PolicyRunner(const Policy& policy, robot::RobotLink& link, const PolicyRunnerOptions& options);
  ~PolicyRunner();  // stops and joins the policy thread
  PolicyRunner(const PolicyRunner&) = delete;
  PolicyRunner& operator=(const PolicyRunner&) = delete;

  /// A prepared frame at host time `t_ns`: at least config().points points, x y z interleaved.
  /// Throws std::invalid_argument when it has fewer. Copies what it keeps; never blocks on the
  /// policy.
  void push_frame(int64_t t_ns, std::span<const float> xyz);

  /// Runs until options.duration_s, an abort or `stop`. Blocks. Call once.
  PolicyRunReport run(const std::atomic<bool>& stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::inference
