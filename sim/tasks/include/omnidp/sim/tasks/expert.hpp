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
#include "omnidp/teleop/loco_mapping.hpp"
#include "omnidp/xr/xr_trace.hpp"

namespace omnidp::sim::tasks {

struct ExpertOptions {
  uint64_t seed = 0;      // the operator's variation (timing, approach, grasp, tremor)
  bool vary = true;       // false: the nominal plan, no variation
  double rate_hz = 72.0;  // XR frame rate (Quest 3) [Hz]
  // Where the simulator's pelvis stands: the G1's own height, 0.793 m, which teleop keeps (the
  // session does not send the loco map's first height; measured from /raw/sim/base_pose).
  double pelvis_height_m = 0.793;
  double tremor_m = 0.002;  // amplitude of the slow hand wander [m]
  // Walking (pour-ov): the session's joystick map, which the expert inverts to cover a planned
  // distance and turn (the sticks held for distance / speed), and the speeds it walks at.
  teleop::LocoMappingOptions loco;
  double walk_vx_m_s = 0.25;      // forward [m/s]
  double walk_vx_back_m_s = 0.2;  // backward [m/s]
  double walk_vy_m_s = 0.2;       // sideways [m/s]
  double walk_dyaw_rad_s = 0.5;   // turning [rad/s]
  // pour-ov, all in the pelvis frame [m, rad]:
  double pour_take_ahead_m = 0.31, pour_take_side_m = 0.12;  // where the cup lies when taken
  // The grasp: the cup's centre from the end-effector, ahead and inwards, and the end-effector's
  // height above the cup's centre (the index finger then lies below the rim, the middle finger
  // above the stand: docs/sim.md "pour-ov"); reached with the pelvis lowered to
  // pour_grasp_pelvis_m through the loco map (A held), raised back to the map's height_max (B)
  // once the cup is lifted. The hand steps up held pour_step_outward_m outwards of its rest
  // (beside the cup's path), goes up beside the cup and in over the grasp pour_approach_m above
  // it (with the pelvis at the stand height; the arm's reach limits it), then down.
  double pour_grasp_ahead_m = 0.065, pour_grasp_inward_m = 0.038, pour_grasp_above_m = 0.005;
  double pour_grasp_pelvis_m = 0.72, pour_step_outward_m = 0.08, pour_approach_m = 0.13;
  double pour_lift_m = 0.06;  // how high the cup is lifted
  // Where the cup is held at the bowl (ahead, to the side; raised above the lift).
  double pour_at_ahead_m = 0.31, pour_at_side_m = 0.12, pour_raise_m = 0.04;
  double pour_tilt_rad = 2.0;  // the wrist's roll that tips the cup
  // Where the balls fall relative to the upright cup's centre (ahead, inwards). Measured: tipped
  // at the bowl, the cup's centre lay 8 cm outwards of where it stood upright (the wrist rolls
  // about the end-effector, outside the cup), and the balls fell ~4 cm outwards of that spot
  // (with 6 cm inwards assumed, 3 of 8 pours reached the bowl: 8 of 8 with -4 cm).
  double pour_fall_ahead_m = 0.0, pour_fall_inward_m = -0.04;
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
