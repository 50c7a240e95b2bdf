#pragma once
// Closed-loop evaluation's arithmetic (`omnidp eval`): a trial's outcome, the success rate with
// its 95 % interval, the report table. Pure: no MuJoCo, no I/O.

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "omnidp/sim/tasks/task.hpp"

namespace omnidp::sim::tasks {

/// A binomial proportion with its Wilson score interval (good at 0 and N successes, unlike the
/// normal approximation). All NaN for zero trials.
struct SuccessInterval {
  double rate = 0;  // successes / trials
  double low = 0, high = 0;
};
/// z = 1.96: the 95 % interval.
SuccessInterval wilson_interval(int successes, int trials, double z = 1.959963984540054);

/// How a trial ended.
enum class TrialEnd {
  kSuccess,    // the predicate held (first time: duration_s)
  kTimeLimit,  // the task's time limit passed without it
  kPolicyEnd,  // the policy ended (a replay played out, an abort) and the scene settled without it
  kStopped,    // the user stopped the evaluation
  // The robot's trunk or legs pushed the fixed scene (the table, the stand) harder than the
  // evaluation allows: a real G1 would have been knocked over or stopped there; the simulated
  // base is kinematic and would have walked on through. A failure.
  kCollision,
};
std::string to_text(TrialEnd end);

struct TrialResult {
  int index = 0;             // 0-based
  uint64_t layout_seed = 0;  // make_layout(kind, layout_seed)
  bool success = false;
  TrialEnd end = TrialEnd::kTimeLimit;
  double duration_s = 0;   // simulated time until success, or until the trial ended [s]
  std::string verdict;     // TaskVerdict::summary at the end (or at success)
  std::string policy_end;  // what the safety layer said ("completed", the abort reason)
  // The task's object to carry (pick-place: the box, pour-ov: the cup): its greatest height
  // above where it stood at the first snapshot [m]; NaN when never seen. A box pushed or
  // knocked into the zone satisfies the predicate too: this tells a carried one (> 2 cm).
  double object_rise_max_m = std::numeric_limits<double>::quiet_NaN();
  // The robot's pelvis (the simulator's base) from its first snapshot: the greatest distance
  // walked from there (horizontal) [m], the greatest turn from its heading [rad], its lowest
  // height [m]. A policy that never walks to pour-ov's cup shows it here. NaN when never seen.
  double base_travel_max_m = std::numeric_limits<double>::quiet_NaN();
  double base_turn_max_rad = std::numeric_limits<double>::quiet_NaN();
  // The greatest turn towards the side the carried object stood on at the start (its bearing
  // from the start heading) [rad]: pour-ov's cup stands beside the robot, so a policy that
  // turns the wrong way shows 0 here however far it turned (the first snapshot's no turn is
  // the floor). NaN when never seen.
  double base_turn_toward_object_max_rad = std::numeric_limits<double>::quiet_NaN();
  double base_height_min_m = std::numeric_limits<double>::quiet_NaN();
  // The robot against the fixed scene (table, stand, bowl; the simulator's scene_contact): the
  // greatest normal force of its trunk and legs and of its arms and hands [N], and the simulated
  // time its trunk or legs first touched it [s]. The simulated base is kinematic, so a policy
  // that walks into the table is not stopped by it: this says it did. NaN when never measured;
  // the first touch NaN also when it never touched (its force then reads 0).
  double body_scene_force_max_n = std::numeric_limits<double>::quiet_NaN();
  double arms_scene_force_max_n = std::numeric_limits<double>::quiet_NaN();
  double body_scene_first_touch_s = std::numeric_limits<double>::quiet_NaN();
  // Where the trunk or legs touched (the hardest contact of that step): at the first touch and
  // at the greatest force, the robot's body (URDF link) and the scene's geom ("table_top",
  // "cup_stand", ...). Empty when they never touched or it was never measured.
  std::string body_scene_first_touch_robot_body, body_scene_first_touch_scene_geom;
  std::string body_scene_force_max_robot_body, body_scene_force_max_scene_geom;
  // Simulated time the simulator gave up to keep pace with real time (a starved CPU) [s]: the
  // trial did not run at the requested speed for that long. NaN when never measured.
  double sim_lag_given_up_s = std::numeric_limits<double>::quiet_NaN();
};

/// The object `object_rise_max_m` follows: "box" (pick-place), "cup" (pour-ov).
std::string carried_object(TaskKind kind);

/// The base's turn from `start` to `now` (x, y, z [m], yaw [rad] in the world), wrapped to
/// [−π, π] (a turn of more than π one way reads as the other), positive towards the side the
/// carried object stands on in the layout as seen from `start` (its bearing from that heading);
/// no turn is +0. NaN when the layout has no such object.
double turn_toward_object(const TaskLayout& layout, const std::array<double, 4>& start,
                          const std::array<double, 4>& now);

/// The report: one line per trial (index, seed, outcome, duration, verdict), then the rate
/// "k / N = r % (95 % interval lo–hi %)". Stopped trials are listed but not counted.
std::string success_table(const std::string& task, const std::string& policy,
                          const std::vector<TrialResult>& trials);

/// Trials counted in the rate (all but kStopped) and their successes.
struct TrialCounts {
  int trials = 0, successes = 0;
};
TrialCounts count_trials(const std::vector<TrialResult>& trials);

}  // namespace omnidp::sim::tasks
