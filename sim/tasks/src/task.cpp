#include "omnidp/sim/tasks/task.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "split_mix.hpp"

namespace omnidp::sim::tasks {

namespace {

// The layouts' numbers: a seed-salted SplitMix64.
class Rng : public detail::SplitMix64 {
 public:
  explicit Rng(uint64_t seed) : SplitMix64(seed ^ 0x6f6d6e6964702d74ULL) {}
};

// pour-ov: the table and the cup's stand (0.72 m: the hands at rest, the waist sagging under
// them, pass 3 cm over the table's edge as the robot turns).
constexpr double kTableTop = 0.72;
// pick-place: a table at the height and distance the G1's hand reaches with the palm turned
// inwards and the pelvis taken for 0.74 m (it stands at 0.793 m: docs/sim.md "Tasks", reach).
constexpr double kPickTableTop = 0.78, kPickTableFront = 0.20, kPickTableBack = 0.80;
constexpr double kPi = 3.14159265358979323846;

double dist2d(const std::array<double, 3>& a, double x, double y) {
  return std::hypot(a[0] - x, a[1] - y);
}

TaskLayout base_layout(TaskKind kind, uint64_t seed, double time_limit_s) {
  TaskLayout l;
  l.kind = kind;
  l.seed = seed;
  l.time_limit_s = time_limit_s;
  l.table_top_z = kTableTop;
  return l;
}

TaskLayout pick_place(uint64_t seed) {
  Rng rng(seed);
  TaskLayout l = base_layout(TaskKind::kPickPlace, seed, 30);
  l.table_top_z = kPickTableTop;
  l.table_front_x = kPickTableFront;
  l.table_back_x = kPickTableBack;
  l.zone_half_size = 0.06;
  // The box on one side (the arm on that side takes it), the zone near the middle: both within
  // that hand's reach (0.28-0.34 m ahead of the pelvis).
  const double side = rng.coin() ? 1.0 : -1.0;  // -1: the box to the right
  TaskObject box;
  box.name = "box";
  box.shape = "box";
  const double half = rng.uniform(0.022, 0.028);
  box.size = {half, half, rng.uniform(0.022, 0.028)};
  box.mass = rng.uniform(0.08, 0.15);
  box.pos = {rng.uniform(0.28, 0.34), side * rng.uniform(0.10, 0.155), l.table_top_z + box.size[2]};
  box.yaw = rng.uniform(-0.3, 0.3);
  box.rgba = {0.9, 0.1, 0.1, 1};
  do {  // towards the middle (and a little past it), 13-17 cm from the box
    l.zone_center = {rng.uniform(0.28, 0.34), box.pos[1] - side * rng.uniform(0.13, 0.17)};
  } while (dist2d(box.pos, l.zone_center[0], l.zone_center[1]) < 0.13);
  l.objects.push_back(box);
  const int distractors = rng.coin() ? 2 : 1;
  for (int i = 0; i < distractors; ++i) {
    TaskObject d;
    d.name = "distractor_" + std::to_string(i);
    d.shape = "cylinder";
    d.size = {rng.uniform(0.025, 0.035), rng.uniform(0.04, 0.06), 0};
    d.mass = rng.uniform(0.05, 0.1);
    d.rgba = {0.2, 0.3 + 0.3 * i, 0.8, 1};
    for (int tries = 0;; ++tries) {
      d.pos = {rng.uniform(0.50, 0.72), rng.uniform(-0.35, 0.35), l.table_top_z + d.size[1]};
      bool clear = dist2d(d.pos, box.pos[0], box.pos[1]) > 0.15 &&
                   dist2d(d.pos, l.zone_center[0], l.zone_center[1]) > 0.15;
      for (const auto& o : l.objects)
        if (o.name.rfind("distractor_", 0) == 0)
          clear = clear && dist2d(d.pos, o.pos[0], o.pos[1]) > 0.1;
      if (clear || tries > 200) break;
    }
    l.objects.push_back(d);
  }
  return l;
}

TaskLayout pour_ov(uint64_t seed) {
  Rng rng(seed);
  TaskLayout l = base_layout(TaskKind::kPourOv, seed, 45);
  const double side = rng.coin() ? 1.0 : -1.0;  // the cup to the left or to the right
  // At least 10 cm ahead: nearer, the shoulder hides the cup from the head MID-360 until the
  // robot turns (0-3 of a frame's 20 000 rays on it; 15-48 from 10 cm on). At most 18 cm: 65.8°
  // or more from forward, far outside a head camera's view (a D435: about 86° across in depth, 69°
  // in colour).
  const double stand_x = rng.uniform(0.10, 0.18), stand_y = side * rng.uniform(0.40, 0.50);
  l.cup_stand = {stand_x, stand_y, kTableTop};
  TaskObject cup;
  cup.name = "cup";
  cup.shape = "cup";
  // 9-10 cm tall: grasped at its centre height the Dex3-1's index finger lies below the rim and
  // the middle finger above the stand, the thumb opposite: held by three fingers (a 7-8 cm cup
  // pivoted about the two that reached it and tipped in 6 of 16; docs/sim.md "pour-ov").
  cup.size = {rng.uniform(0.030, 0.036), rng.uniform(0.045, 0.050), 0.004};
  cup.mass = 0.06;
  cup.pos = {stand_x, stand_y, kTableTop + cup.size[1]};
  cup.yaw = rng.uniform(-kPi, kPi);
  cup.rgba = {0.95, 0.95, 0.95, 1};
  l.objects.push_back(cup);
  l.balls = 4;
  l.min_in_bowl = 3;
  const double r = 0.009, inner = cup.size[0] - cup.size[2];
  for (int i = 0; i < l.balls; ++i) {  // two layers of two, inside the cup
    TaskObject b;
    b.name = "ball_" + std::to_string(i);
    b.shape = "sphere";
    b.size = {r, 0, 0};
    b.mass = 0.004;
    const double a = cup.yaw + (i % 2) * kPi + (i / 2) * kPi / 2;
    const double off = std::min(inner - r - 0.002, r + 0.001);
    b.pos = {stand_x + off * std::cos(a), stand_y + off * std::sin(a),
             kTableTop + cup.size[2] + r + 0.001 + (i / 2) * (2 * r + 0.002)};
    b.rgba = {0.95, 0.6, 0.1, 1};
    l.objects.push_back(b);
  }
  l.bowl_inner_radius = rng.uniform(0.065, 0.08);
  l.bowl_height = 0.04;
  // Beyond the hands' sweep as the robot turns to the cup and back (0.42-0.50 m ahead, the
  // idle hand caught on the bowl's wall and the waist twisted 0.2 rad: measured).
  l.bowl_center = {rng.uniform(0.48, 0.55), side * rng.uniform(-0.02, 0.12), kTableTop + 0.005};
  TaskObject d;
  d.name = "distractor_0";
  d.shape = "box";
  d.size = {rng.uniform(0.02, 0.03), rng.uniform(0.02, 0.03), rng.uniform(0.03, 0.05)};
  d.mass = 0.1;
  d.pos = {rng.uniform(0.60, 0.75), -side * rng.uniform(0.10, 0.30), kTableTop + d.size[2]};
  d.yaw = rng.uniform(-0.8, 0.8);
  d.rgba = {0.2, 0.6, 0.3, 1};
  l.objects.push_back(d);
  return l;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}
std::string vec(std::initializer_list<double> v) {
  std::ostringstream o;
  o.precision(6);
  bool first = true;
  for (double x : v) {
    if (!first) o << ' ';
    o << x;
    first = false;
  }
  return o.str();
}
std::string rgba(const std::array<double, 4>& c) { return vec({c[0], c[1], c[2], c[3]}); }

const TaskObject* find(const TaskLayout& l, const std::string& name) {
  for (const auto& o : l.objects)
    if (o.name == name) return &o;
  return nullptr;
}

const BodyPose& pose_of(const std::vector<BodyPose>& poses, const std::string& name) {
  for (const auto& p : poses)
    if (p.name == name) return p;
  throw std::invalid_argument("task: no pose for object '" + name + "'");
}

// v rotated by the unit quaternion q (w, x, y, z).
std::array<double, 3> rotate(const std::array<double, 4>& q, const std::array<double, 3>& v) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]),
               tz = 2 * (x * v[1] - y * v[0]);
  return {v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz),
          v[2] + w * tz + (x * ty - y * tx)};
}

}  // namespace

TaskKind parse_task(const std::string& name) {
  if (name == "pick-place") return TaskKind::kPickPlace;
  if (name == "pour-ov") return TaskKind::kPourOv;
  throw std::invalid_argument("--task must be pick-place or pour-ov (got '" + name + "')");
}

std::string to_text(TaskKind kind) { return kind == TaskKind::kPourOv ? "pour-ov" : "pick-place"; }

TaskLayout make_layout(TaskKind kind, uint64_t seed) {
  return kind == TaskKind::kPourOv ? pour_ov(seed) : pick_place(seed);
}

std::string scene_mjcf(const TaskLayout& l) {
  std::ostringstream s;
  s << "<scene>\n"
    << "  <geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\" rgba=\"0.8 0.8 0.8 1\"/>\n"
    << "  <body name=\"table\" pos=\"" << num((l.table_front_x + l.table_back_x) / 2) << " 0 "
    << num(l.table_top_z / 2) << "\">\n"
    << "    <geom name=\"table_top\" type=\"box\" size=\""
    << num((l.table_back_x - l.table_front_x) / 2) << " 0.60 " << num(l.table_top_z / 2)
    << "\" rgba=\"0.6 0.4 0.2 1\"/>\n  </body>\n"
    << "  <geom name=\"wall_back\" type=\"box\" pos=\"-2.0 0 1.0\" size=\"0.05 3 1.0\" "
       "rgba=\"0.9 0.9 0.85 1\"/>\n";
  if (l.kind == TaskKind::kPickPlace) {
    // Drawn, not felt: no collisions.
    s << "  <geom name=\"zone\" type=\"box\" contype=\"0\" conaffinity=\"0\" pos=\""
      << vec({l.zone_center[0], l.zone_center[1], l.table_top_z + 0.0005}) << "\" size=\""
      << vec({l.zone_half_size, l.zone_half_size, 0.0005}) << "\" rgba=\"0.1 0.8 0.2 1\"/>\n";
  } else {
    s << "  <geom name=\"cup_stand\" type=\"box\" pos=\""
      << vec({l.cup_stand[0], l.cup_stand[1], l.cup_stand[2] / 2}) << "\" size=\""
      << vec({0.08, 0.08, l.cup_stand[2] / 2}) << "\" rgba=\"0.5 0.5 0.55 1\"/>\n";
    // The bowl: a floor and 16 wall segments around it (static).
    const double wall = 0.005, ri = l.bowl_inner_radius, h = l.bowl_height;
    const auto& c = l.bowl_center;
    s << "  <geom name=\"bowl_floor\" type=\"cylinder\" pos=\"" << vec({c[0], c[1], c[2] - 0.0025})
      << "\" size=\"" << vec({ri + wall, 0.0025}) << "\" rgba=\"0.3 0.5 0.9 1\"/>\n";
    for (int k = 0; k < 16; ++k) {
      const double a = 2 * kPi * k / 16, rr = ri + wall / 2;
      s << "  <geom name=\"bowl_wall_" << k << "\" type=\"box\" pos=\""
        << vec({c[0] + rr * std::cos(a), c[1] + rr * std::sin(a), c[2] + h / 2}) << "\" euler=\""
        << vec({0, 0, a}) << "\" size=\"" << vec({wall / 2, rr * std::tan(kPi / 16) + 0.001, h / 2})
        << "\" rgba=\"0.3 0.5 0.9 1\"/>\n";
    }
  }
  for (const auto& o : l.objects) {
    s << "  <body name=\"" << o.name << "\" pos=\"" << vec({o.pos[0], o.pos[1], o.pos[2]})
      << "\" euler=\"" << vec({0, 0, o.yaw}) << "\">\n    <freejoint/>\n";
    const std::string colour = rgba(o.rgba);
    if (o.shape == "box") {
      s << "    <geom type=\"box\" size=\"" << vec({o.size[0], o.size[1], o.size[2]})
        << "\" mass=\"" << num(o.mass) << "\" friction=\"1.2 0.01 0.001\" rgba=\"" << colour
        << "\"/>\n";
    } else if (o.shape == "cylinder") {
      s << "    <geom type=\"cylinder\" size=\"" << vec({o.size[0], o.size[1]}) << "\" mass=\""
        << num(o.mass) << "\" rgba=\"" << colour << "\"/>\n";
    } else if (o.shape == "sphere") {
      s << "    <geom type=\"sphere\" size=\"" << num(o.size[0]) << "\" mass=\"" << num(o.mass)
        << "\" rgba=\"" << colour << "\"/>\n";
    } else {  // cup: a floor and 12 wall segments, open at the top; the mass shared out
      const double r = o.size[0], hh = o.size[1], wall = o.size[2];
      const double m = o.mass / 13;
      s << "    <geom type=\"cylinder\" pos=\"0 0 " << num(-hh + wall / 2) << "\" size=\""
        << vec({r, wall / 2}) << "\" mass=\"" << num(m) << "\" rgba=\"" << colour << "\"/>\n";
      for (int k = 0; k < 12; ++k) {
        const double a = 2 * kPi * k / 12, rr = r - wall / 2;
        s << "    <geom type=\"box\" pos=\"" << vec({rr * std::cos(a), rr * std::sin(a), wall / 2})
          << "\" euler=\"" << vec({0, 0, a}) << "\" size=\""
          << vec({wall / 2, rr * std::tan(kPi / 12) + 0.0008, hh - wall / 2}) << "\" mass=\""
          << num(m) << "\" friction=\"1.2 0.01 0.001\" rgba=\"" << colour << "\"/>\n";
      }
    }
    s << "  </body>\n";
  }
  s << "</scene>\n";
  return s.str();
}

TaskVerdict evaluate(const TaskLayout& l, const std::vector<BodyPose>& poses) {
  for (const auto& o : l.objects) (void)pose_of(poses, o.name);  // all there, or named
  TaskVerdict v;
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  if (l.kind == TaskKind::kPickPlace) {
    const TaskObject& box = *find(l, "box");
    const BodyPose& p = pose_of(poses, "box");
    double bottom = p.pos[2];
    for (int c = 0; c < 8; ++c) {  // the lowest corner, however the box lies
      const auto d = rotate(p.quat, {(c & 1 ? 1 : -1) * box.size[0], (c & 2 ? 1 : -1) * box.size[1],
                                     (c & 4 ? 1 : -1) * box.size[2]});
      bottom = std::min(bottom, p.pos[2] + d[2]);
    }
    v.box_from_zone = {p.pos[0] - l.zone_center[0], p.pos[1] - l.zone_center[1]};
    v.box_bottom_above_table = bottom - l.table_top_z;
    const bool over = std::abs(v.box_from_zone[0]) <= l.zone_half_size &&
                      std::abs(v.box_from_zone[1]) <= l.zone_half_size;
    const bool resting = v.box_bottom_above_table <= l.rest_tolerance_m &&
                         v.box_bottom_above_table >= -l.rest_tolerance_m;
    v.success = over && resting;
    s << "box " << v.box_from_zone[0] << ", " << v.box_from_zone[1]
      << " m from the zone's centre (within " << l.zone_half_size
      << "): " << (over ? "over it" : "not over it") << "; its bottom " << v.box_bottom_above_table
      << " m above the table (rests within " << l.rest_tolerance_m
      << "): " << (resting ? "resting" : "not resting");
  } else {
    for (const auto& o : l.objects) {
      if (o.shape != "sphere") continue;
      const BodyPose& p = pose_of(poses, o.name);
      const double radial = std::hypot(p.pos[0] - l.bowl_center[0], p.pos[1] - l.bowl_center[1]);
      const double up = p.pos[2] - l.bowl_center[2];
      if (radial < l.bowl_inner_radius && up > 0 && up < l.bowl_height) ++v.balls_in_bowl;
    }
    v.success = v.balls_in_bowl >= l.min_in_bowl;
    s << v.balls_in_bowl << " of " << l.balls << " balls in the bowl (" << l.min_in_bowl
      << " needed)";
  }
  v.summary = (v.success ? "success: " : "failure: ") + s.str();
  return v;
}

std::vector<std::pair<std::string, std::vector<double>>> predicate_geometry(const TaskLayout& l) {
  if (l.kind == TaskKind::kPourOv)
    return {{"bowl_center", {l.bowl_center[0], l.bowl_center[1], l.bowl_center[2]}},
            {"bowl_inner_radius", {l.bowl_inner_radius}},
            {"bowl_height", {l.bowl_height}},
            {"cup_stand", {l.cup_stand[0], l.cup_stand[1], l.cup_stand[2]}},
            {"table_top_z", {l.table_top_z}}};
  return {{"zone_center", {l.zone_center[0], l.zone_center[1]}},
          {"zone_half_size", {l.zone_half_size}},
          {"table_top_z", {l.table_top_z}},
          {"rest_tolerance_m", {l.rest_tolerance_m}}};
}

}  // namespace omnidp::sim::tasks
