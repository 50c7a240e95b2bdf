#pragma once
// Runs a policy over the recorded observations of an episode and compares its action chunks with
// the recorded actions (`omnidp infer`).

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "omnidp/inference/policy.hpp"

namespace omnidp::inference {

struct EvaluateOptions {
  int every = 1;          // evaluate at every N-th frame
  uint64_t seed = 1;      // sampler noise
  int64_t max_steps = 0;  // 0: all
};

struct EvaluateReport {
  int64_t steps = 0;             // policy evaluations
  int64_t steps_unmeasured = 0;  // steps left out: a frame of the window without measured joints
  double rms_rad = 0;            // over every predicted step that has a recorded action
  double first_rms_rad = 0;      // the chunk's first action only
  double arms_rms_rad = 0, hands_rms_rad = 0;
  double hold_rms_rad = 0;  // baseline over the same steps: hold the current upper-body pose
  std::vector<double> per_joint_rms;  // 28: joints 15..42
  /// A policy with loco columns: RMS of its vx, vy [m/s], dyaw [rad/s] against /loco_command
  /// (one number over the three); NaN for a policy without them.
  double loco_velocity_rms = std::numeric_limits<double>::quiet_NaN();
  double step_ms_median = 0, step_ms_p90 = 0;
};

/// Frames k - T + 1 .. k (the first `points` points of each, a uniform sample already) and the
/// state qpos[k] go in; the chunk is compared with action[k .. k + H - 1].
/// Throws std::runtime_error if the episode has too few frames or points for the policy.
EvaluateReport evaluate_episode(const Policy& policy, const std::filesystem::path& episode,
                                const EvaluateOptions& options);

}  // namespace omnidp::inference
