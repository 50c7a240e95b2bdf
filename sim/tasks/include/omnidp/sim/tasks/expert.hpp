#pragma once
// The scripted expert of `omnidp generate`: from a task's layout, the XR frames an operator's
// controllers would send to do the task — an xr::XrTrace that the teleop session plays exactly
// as a human's (ArmMapping clutch -> Ipopt IK -> command filter -> DDS). Pure: no I/O.
//
// It plans wrist waypoints in torso_link (x forward, y left, z up [m]; the robot standing at the
// world origin, facing +x, its pelvis at pelvis_height_m, the waist straight) and turns them into
// controller poses relative to the engage pose (ArmMapping: the wrist follows the controller's
// displacement from where it was engaged, scale 1). Grasps are side grasps with the palm turned
// inwards, as the G1's Dex3-1 hand holds at its zero pose: the object between the palm, the
// thumb and the two fingers, closed by the trigger (docs/sim.md "Generated demonstrations").

#include <cstdint>
#include <string>

#include "omnidp/sim/tasks/task.hpp"
#include "omnidp/xr/xr_trace.hpp"

namespace omnidp::sim::tasks {

struct ExpertOptions {
  uint64_t seed = 0;              // the operator's variation (timing, approach, grasp, tremor)
  bool vary = true;               // false: the nominal plan, no variation
  double rate_hz = 72.0;          // XR frame rate (Quest 3) [Hz]
  double pelvis_height_m = 0.74;  // teleop's stand height (LocoMappingOptions::height_default)
  double tremor_m = 0.002;        // amplitude of the slow hand wander [m]
  void validate() const;
};

struct ExpertPlan {
  xr::XrTrace trace;  // t_ns from 0; X pressed at the start and to save at the end
  std::string arm;    // "right" | "left": the hand doing the task
  double duration_s = 0;
  std::string steps;  // the plan in words (waypoint times), for logs
};

/// The plan for `layout`. Throws std::invalid_argument for a task it has no plan for.
ExpertPlan plan_expert(const TaskLayout& layout, const ExpertOptions& options = {});

}  // namespace omnidp::sim::tasks
