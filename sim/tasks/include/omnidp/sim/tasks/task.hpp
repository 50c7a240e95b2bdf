#pragma once
// Simulated tasks (docs/sim.md "Tasks"): a seeded layout of the objects, the MJCF scene made of
// it, and the success predicate judged on the objects' poses. Pure: no MuJoCo, no I/O.
//
// World frame: x forward of the robot's start, y left, z up, floor at z = 0, the robot's pelvis
// over the origin. Lengths [m], angles [rad], masses [kg].
//
//   pick-place  a box from a random pose on the table into a marked square zone on the table;
//               success: the box's centre over the zone and the box resting on the table top
//               (its bottom within rest_tolerance_m of it), when judged.
//   pour-ov     a cup holding a few small balls stands on a stand beside the robot, outside a
//               forward head camera's view (more than 60° from forward); a bowl on the table;
//               success: at least min_in_bowl balls inside the bowl (within its inner radius,
//               between its floor and rim).

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace omnidp::sim::tasks {

enum class TaskKind { kPickPlace, kPourOv };

/// "pick-place" | "pour-ov" <-> kind. Throws std::invalid_argument naming the tasks.
TaskKind parse_task(const std::string& name);
std::string to_text(TaskKind kind);

/// One free (movable) object of a layout.
struct TaskObject {
  std::string name;              // MuJoCo body name: box, cup, ball_0.., distractor_0..
  std::string shape;             // "box" | "cylinder" | "sphere" | "cup" (hollow, open top)
  std::array<double, 3> size{};  // box: half extents; cylinder/cup: radius, half height, wall;
                                 // sphere: radius
  std::array<double, 3> pos{};   // initial centre [m]
  double yaw = 0;                // initial rotation about z [rad]
  double mass = 0;               // [kg]
  std::array<double, 4> rgba{1, 1, 1, 1};
};

struct TaskLayout {
  TaskKind kind = TaskKind::kPickPlace;
  uint64_t seed = 0;
  double time_limit_s = 0;      // a trial ends unsuccessful after this long
  double table_top_z = 0.75;    // [m]
  double table_front_x = 0.35;  // the table's edge nearest the robot [m]
  double table_back_x = 1.05;   // its far edge [m]; it spans y -0.6..0.6
  std::vector<TaskObject> objects;
  // pick-place: the target zone, a square on the table top.
  std::array<double, 2> zone_center{};  // x, y [m]
  double zone_half_size = 0;            // [m]
  double rest_tolerance_m = 0.02;       // the box's bottom at most this far above the table top
  // pour-ov: the bowl (hollow cylinder on the table) and what counts as poured.
  std::array<double, 3> bowl_center{};  // x, y, z of its floor's top face [m]
  double bowl_inner_radius = 0;         // [m]
  double bowl_height = 0;               // rim above its floor [m]
  int balls = 0;                        // how many the cup holds
  int min_in_bowl = 0;                  // how many must land in the bowl
  std::array<double, 3> cup_stand{};    // x, y [m] of the stand the cup starts on, its top z
};

/// A seeded layout: the same task and seed give the same layout on every machine (a portable
/// generator, not std::uniform_*_distribution).
TaskLayout make_layout(TaskKind kind, uint64_t seed);

/// The layout as an MJCF <scene> fragment for sim::World (floor, table, the objects with free
/// joints, the zone or bowl and the cup's stand, a back wall).
std::string scene_mjcf(const TaskLayout& layout);

/// Pose of a free body in the world.
struct BodyPose {
  std::string name;
  std::array<double, 3> pos{};             // [m]
  std::array<double, 4> quat{1, 0, 0, 0};  // w, x, y, z
};

/// What the predicate found.
struct TaskVerdict {
  bool success = false;
  std::string summary;  // one line: what was measured against what
  // pick-place: the box's centre from the zone's centre (x, y) and its bottom above the table.
  std::array<double, 2> box_from_zone{};
  double box_bottom_above_table = 0;
  // pour-ov: balls inside the bowl.
  int balls_in_bowl = 0;
};

/// Judges the layout's predicate on the objects' poses (every object of the layout must be
/// there: std::invalid_argument names the one missing).
TaskVerdict evaluate(const TaskLayout& layout, const std::vector<BodyPose>& poses);

/// The fixed geometry evaluate() judges against, named as an episode's /raw/sim attributes:
/// pick-place: zone_center [x, y], zone_half_size, table_top_z, rest_tolerance_m; pour-ov:
/// bowl_center [x, y, z], bowl_inner_radius, bowl_height, cup_stand [x, y, z], table_top_z
/// (world frame, metres).
std::vector<std::pair<std::string, std::vector<double>>> predicate_geometry(
    const TaskLayout& layout);

}  // namespace omnidp::sim::tasks
