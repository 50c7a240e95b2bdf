#include "omnidp/sim/tasks/expert.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "split_mix.hpp"

namespace omnidp::sim::tasks {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The operator's variation: a seed-salted SplitMix64, as the layouts (portable).
class Rng : public detail::SplitMix64 {
 public:
  explicit Rng(uint64_t seed) : SplitMix64(seed ^ 0x6578706572742d31ULL) {}
};

double smooth(double x) {  // 0..1 -> 0..1, zero slope at both ends
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// One key of the active hand: the wrist (end-effector) target in torso_link, its rotation from
// the engage orientation (torso_link axes, applied before it), the trigger.
struct Key {
  double t;
  Eigen::Vector3d ee;
  Eigen::Quaterniond rot;
  double trigger;
};

// A stretch of walking: the sticks held from t0_s to t1_s (LocoMapping: left y forward, left x
// right, right x turns right), zero outside.
struct Walk {
  double t0_s, t1_s;
  double left_x, left_y, right_x;
};

// The stand height changed: the right controller's B (raise) or A (lower) held from t0_s to
// t1_s (LocoMapping: the height moves at height_rate while a button is held).
struct HeightPress {
  double t0_s, t1_s;
  bool raise;
};

Eigen::Quaterniond about_z(double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

// The neutral wrist targets (ArmMapping::calibrate at the start: the measured arm, which the
// robot's controller holds at the zero pose) and torso_link's place on the pelvis.
struct Body {
  Eigen::Vector3d ee_neutral[2];    // left, right, in torso_link [m]
  Eigen::Vector3d pelvis_to_torso;  // torso_link origin in the pelvis frame [m]
};

const Body& body() {
  static const Body b = [] {
    Body out;
    const auto& m = robot::RobotModel::g1();
    for (int a = 0; a < 2; ++a) {
      const auto chain = robot::ArmChain::make(m, a == 0 ? robot::Arm::kLeft : robot::Arm::kRight);
      Eigen::Isometry3d ee;
      robot::arm_forward(chain, robot::ArmVector::Zero(), ee);
      out.ee_neutral[a] = ee.translation();
    }
    std::vector<double> q(m.joints().size(), 0.0);
    robot::KinematicsData kd;
    robot::forward_kinematics(m, q, kd);
    out.pelvis_to_torso =
        kd.root_T_link[static_cast<size_t>(m.require_link("torso_link"))].translation();
    return out;
  }();
  return b;
}

}  // namespace

void ExpertOptions::validate() const {
  if (!(rate_hz >= 10 && rate_hz <= 500))
    throw std::invalid_argument("expert: rate_hz must be within 10..500");
  if (!(pelvis_height_m > 0.3 && pelvis_height_m < 1.0))
    throw std::invalid_argument("expert: pelvis_height_m must be within 0.3..1.0");
  if (!(tremor_m >= 0 && tremor_m <= 0.02))
    throw std::invalid_argument("expert: tremor_m must be within 0..0.02");
  loco.validate();
  for (double v : {walk_vx_m_s, walk_vx_back_m_s, walk_vy_m_s, walk_dyaw_rad_s})
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument("expert: the walking speeds must be > 0");
  if (walk_vx_m_s > loco.vx_forward_max || walk_vx_back_m_s > loco.vx_backward_max ||
      walk_vy_m_s > loco.vy_max || walk_dyaw_rad_s > loco.dyaw_max)
    throw std::invalid_argument("expert: a walking speed is above the loco mapping's cap");
  if (!(pour_tilt_rad >= 0 && pour_tilt_rad <= 3.0))
    throw std::invalid_argument("expert: pour_tilt_rad must be within 0..3");
}

namespace {

// The plan in the making: the active hand's keys and the walks, on one timeline.
struct Timeline {
  Rng& rng;
  const ExpertOptions& o;
  std::vector<Key> keys;
  std::vector<Walk> walks;
  std::vector<HeightPress> presses;
  double t = 1.0;                               // engaged at 0.8 s, still until 1.0 s
  double map_height_m = o.loco.height_default;  // the loco map's height so far

  double vary(double nominal, double lo, double hi) {
    return o.vary ? rng.uniform(lo, hi) : nominal;
  }
  // The hand to `ee`, `rot`, `trigger` over a nominal duration (×0.85–1.2 when varied).
  void at(double nominal_s, const Eigen::Vector3d& ee, const Eigen::Quaterniond& rot,
          double trigger) {
    t += nominal_s * vary(1.0, 0.85, 1.2);
    keys.push_back({t, ee, rot, trigger});
  }
  // Walk: forward vx [m/s] (negative: back), left vy [m/s], turn dyaw [rad/s] (left +), for
  // as long as it takes to cover `forward_m`, `left_m`, `turn_rad` together, the hand held where
  // it is. LocoMapping ramps each velocity up and down at the same rate, so a stick held for T
  // seconds covers v·T; the sticks are the inverse of its dead zone and caps.
  void walk(double forward_m, double left_m, double turn_rad) {
    const auto& m = o.loco;
    const double vx_max = forward_m >= 0 ? o.walk_vx_m_s : -o.walk_vx_back_m_s;
    double duration = 0;
    duration = std::max(duration, std::abs(forward_m) / std::abs(vx_max));
    duration = std::max(duration, std::abs(left_m) / o.walk_vy_m_s);
    duration = std::max(duration, std::abs(turn_rad) / o.walk_dyaw_rad_s);
    if (duration <= 0) return;
    // No shorter than the slowest ramp: the ramps then cancel out.
    duration = std::max(duration,
                        std::max(o.walk_vx_m_s / m.accel_linear, o.walk_dyaw_rad_s / m.accel_yaw));
    auto stick = [&](double v, double cap) {  // the deflection that LocoMapping maps to v
      if (v == 0 || cap <= 0) return 0.0;
      const double f = std::clamp(std::abs(v) / cap, 0.0, 1.0);
      return std::copysign(m.dead_zone + f * (1 - m.dead_zone), v);
    };
    // Whole XR frames, the walk's edges halfway between two: the stick is in exactly
    // duration × rate frames, so the turn to the cup and the turn back cancel (with the edges
    // anywhere, each walk gained or lost up to a frame: 7 mrad at 0.5 rad/s).
    const double period_s = 1.0 / o.rate_hz;
    duration = std::ceil(duration * o.rate_hz - 1e-9) * period_s;
    const double vx = forward_m / duration, vy = left_m / duration, dyaw = turn_rad / duration;
    Walk w;
    w.t0_s = (std::ceil(t * o.rate_hz - 1e-9) - 0.5) * period_s;
    w.t1_s = w.t0_s + duration;
    w.left_y = stick(vx, vx >= 0 ? m.vx_forward_max : m.vx_backward_max);
    w.left_x = -stick(vy, m.vy_max);
    w.right_x = -stick(dyaw, m.dyaw_max);
    walks.push_back(w);
    // Then still until the velocities have ramped down (and a little more).
    const double ramp =
        std::max(std::abs(vx) / m.accel_linear,
                 std::max(std::abs(vy) / m.accel_linear, std::abs(dyaw) / m.accel_yaw));
    const Key last = keys.back();
    t = w.t1_s + ramp + 0.4;
    keys.push_back({t, last.ee, last.rot, last.trigger});
  }

  // From the time the next key starts, hold A or B until the loco map's height is `height_m`
  // (the simulator's base follows at its own rate; the first height the map sends is its first
  // change, docs/teleop.md).
  void set_height(double height_m) {
    const double d = height_m - map_height_m;
    if (d == 0) return;
    if (!(o.loco.height_rate > 0) || height_m < o.loco.height_min || height_m > o.loco.height_max)
      throw std::invalid_argument("expert: the loco map cannot bring the height to " +
                                  std::to_string(height_m) + " m");
    presses.push_back({t, t + std::abs(d) / o.loco.height_rate, d > 0});
    map_height_m = height_m;
  }
};

// The controller frames of a timeline (OpenXR axes relative to the head): the engage pose is c0
// with the identity orientation; a wrist displacement d (robot axes) is the controller's, B^T d.
ExpertPlan to_trace(const Timeline& tl, int arm, Rng& rng, const ExpertOptions& o, double release_s,
                    double save_s, double end_s) {
  const Body& b = body();
  const Eigen::Vector3d neutral = b.ee_neutral[arm];
  const auto& keys = tl.keys;
  const Eigen::Matrix3d B = xr::robot_from_openxr();
  const Eigen::Vector3d c0[2] = {{-0.20, -0.30, -0.30}, {0.20, -0.30, -0.30}};
  double phase[6];
  for (double& p : phase) p = o.vary ? rng.uniform(0, 2 * kPi) : 0.0;
  ExpertPlan plan;
  plan.arm = arm == 1 ? "right" : "left";
  plan.duration_s = end_s;
  const int n = static_cast<int>(end_s * o.rate_hz);
  for (int k = 0; k <= n; ++k) {
    const double s = k / o.rate_hz;
    xr::XrFrame f;
    f.t_ns = static_cast<int64_t>(std::llround(s * 1e9));
    f.world_T_head.valid = true;
    f.world_T_head.position = {0.0, 1.55, 0.0};
    f.world_T_head.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.03 * std::sin(0.7 * s), Eigen::Vector3d::UnitY()));
    // Where along the keys.
    Key a = keys.front(), c = keys.front();
    for (size_t i = 0; i + 1 < keys.size(); ++i)
      if (s >= keys[i].t) {
        a = keys[i];
        c = keys[i + 1];
      }
    if (s >= keys.back().t) a = c = keys.back();
    const double u = c.t > a.t ? smooth((s - a.t) / (c.t - a.t)) : 1.0;
    Eigen::Vector3d ee = a.ee + u * (c.ee - a.ee);
    const Eigen::Quaterniond rot = a.rot.slerp(u, c.rot);
    const double trig = a.trigger + u * (c.trigger - a.trigger);
    if (o.vary && s > 1.0 && s < keys.back().t)  // a hand is never quite still
      for (int i = 0; i < 3; ++i)
        ee[i] += o.tremor_m * std::sin(2 * kPi * (0.3 + 0.2 * i) * s + phase[i]) *
                 std::sin(2 * kPi * 0.11 * s + phase[3 + i]);
    for (int h = 0; h < 2; ++h) {
      xr::XrController& ctl = h == 0 ? f.left : f.right;
      ctl.head_T_controller.valid = true;
      ctl.head_T_controller.position = c0[h];
      if (h == arm) {
        ctl.head_T_controller.position = c0[h] + B.transpose() * (ee - neutral);
        ctl.head_T_controller.orientation =
            Eigen::Quaterniond(B.transpose() * rot.toRotationMatrix() * B);
        ctl.trigger = trig;
        ctl.grip = s >= 0.8 && s <= release_s ? 1.0 : 0.0;
      }
    }
    for (const Walk& w : tl.walks)
      if (s >= w.t0_s && s < w.t1_s) {
        f.left.stick = {w.left_x, w.left_y};
        f.right.stick = {w.right_x, 0.0};
      }
    for (const HeightPress& h : tl.presses)
      if (s >= h.t0_s && s < h.t1_s) (h.raise ? f.right.button_upper : f.right.button_lower) = true;
    f.left.button_lower = (s >= 0.3 && s < 0.45) || (s >= save_s && s < save_s + 0.15);  // X
    plan.trace.frames.push_back(f);
  }
  return plan;
}

std::string key_times(const std::vector<Key>& keys) {
  std::ostringstream d;
  d.precision(3);
  d << "keys at";
  for (const auto& k : keys) d << " " << k.t;
  return d.str();
}

const TaskObject& object(const TaskLayout& layout, const std::string& name) {
  for (const auto& obj : layout.objects)
    if (obj.name == name) return obj;
  throw std::invalid_argument("expert: the " + to_text(layout.kind) + " layout has no " + name);
}

Eigen::Vector3d torso_in_world(const ExpertOptions& o) {
  return Eigen::Vector3d(0, 0, o.pelvis_height_m) + body().pelvis_to_torso;
}

ExpertPlan plan_pick_place(const TaskLayout& layout, const ExpertOptions& o, Rng& rng) {
  Timeline tl{rng, o, {}, {}, {}};
  // (Before the arms' gravity feed-forward the hand sagged ~5 cm below its targets and the plan
  // aimed 5.3 cm above the heights it names; now it aims at them: docs/sim.md.)
  const Eigen::Vector3d torso = torso_in_world(o);
  auto to_torso = [&](double x, double y, double z) -> Eigen::Vector3d {
    return Eigen::Vector3d(x, y, z) - torso;
  };
  const TaskObject& box_obj = object(layout, "box");
  const TaskObject* box = &box_obj;
  const bool right = box->pos[1] < 0;
  const int arm = right ? 1 : 0;
  const double inward = right ? 1.0 : -1.0;  // +y is towards the middle for the right hand
  // The box's faces as seen by the hand: its yaw folded into ±45°, then what the wrist turns.
  double yaw = std::remainder(box->yaw, kPi / 2);
  yaw = std::clamp(yaw, -0.35, 0.35);
  const Eigen::Quaterniond turned = about_z(yaw), level = about_z(0);
  // The object's centre in the grasp, from the end-effector: 5.5-6.5 cm ahead, 2.3-3.3 cm
  // inwards (measured through the session with the arms' gravity feed-forward: 29 of 30 seeds;
  // 3.3-4.3 cm, right for a hand placed exactly (DexGrasp.*), lets the thumb come down on the box
  // here, the session's wrist targets starting from the arm as measured; docs/sim.md).
  // (Drawn in this order, one per statement: the order GCC gave the constructor's arguments when
  // the plan was tuned; argument order is unspecified in C++.)
  const double grasp_in = tl.vary(0.028, 0.023, 0.033), grasp_ahead = tl.vary(0.06, 0.055, 0.065);
  const Eigen::Vector3d grasp(grasp_ahead, inward * grasp_in, 0);
  const Eigen::Matrix3d turn = turned.toRotationMatrix();
  const Eigen::Vector3d box_c = to_torso(box->pos[0], box->pos[1], box->pos[2]);
  const Eigen::Vector3d ee_grasp = box_c - turn * grasp;
  // Put down over the zone's centre (a little off, as a person would), pressed 8 mm into the
  // table: the arm sags and the IK misses by up to 1 cm, and a box let go above the table falls
  // and is knocked by the opening fingers. 1.5 cm short of the centre: the thumb, straightening
  // as the hand opens, pushes the box 1-4 cm inwards (measured).
  const double place_dy = tl.vary(0, -0.005, 0.005), place_dx = tl.vary(0, -0.005, 0.005);
  const Eigen::Vector3d place_c =
      to_torso(layout.zone_center[0] + place_dx, layout.zone_center[1] - inward * 0.015 + place_dy,
               box->pos[2] - 0.008);
  const Eigen::Vector3d ee_place = place_c - turn * grasp;
  const Eigen::Vector3d up(0, 0, 1);
  const double approach = tl.vary(0.11, 0.095, 0.125), lift = tl.vary(0.06, 0.05, 0.07);
  const Eigen::Vector3d neutral = body().ee_neutral[arm];

  tl.keys.push_back({tl.t, neutral, level, 0});
  // Up first, then across: at rest the fingers lie beside the box at about its height, and a
  // straight line to above it sweeps them through it (measured: most scripted failures were a box
  // tipped in the first second of the approach).
  auto above_rest = [&](double z) -> Eigen::Vector3d {
    return {neutral.x(), neutral.y(), std::max(neutral.z(), z + approach)};
  };
  tl.at(0.8, above_rest(ee_grasp.z()), level, 0);   // up from rest
  tl.at(1.2, ee_grasp + approach * up, turned, 0);  // over the box
  tl.at(1.2, ee_grasp, turned, 0);                  // down around it
  tl.at(0.3, ee_grasp, turned, 0);                  // settle
  tl.at(0.7, ee_grasp, turned, 1);                  // close
  tl.at(0.3, ee_grasp, turned, 1);                  // hold
  tl.at(1.0, ee_grasp + lift * up, turned, 1);      // lift
  tl.at(1.5, ee_place + lift * up, turned, 1);      // carry over the zone
  tl.at(1.0, ee_place, turned, 1);                  // lower
  tl.at(0.6, ee_place, turned, 0);                  // release
  // Out of the grasp sideways (palm away from the box) before going up: straight up, the
  // opened fingers and thumb drag the box along.
  const Eigen::Vector3d away(0, -inward * 0.045, 0);
  tl.at(0.8, ee_place + away, turned, 0);
  tl.at(0.8, ee_place + away + approach * up, turned, 0);  // up
  tl.at(1.0, above_rest(ee_place.z()), level, 0);  // back above the rest pose (not through the box)
  tl.at(0.6, neutral, level, 0);                   // down to it
  const double release_s = tl.t + 0.3, save_s = tl.t + 0.6, end_s = tl.t + 1.2;
  ExpertPlan plan = to_trace(tl, arm, rng, o, release_s, save_s, end_s);
  std::ostringstream d;
  d.precision(3);
  d << plan.arm << " hand: box at " << box->pos[0] << ", " << box->pos[1] << " (yaw " << box->yaw
    << ", grasped at " << yaw << "), zone " << layout.zone_center[0] << ", "
    << layout.zone_center[1] << "; " << key_times(tl.keys) << " s; saved at " << save_s << " s";
  plan.steps = d.str();
  return plan;
}

// pour-ov: the cup stands beside the robot, beyond the arm's reach. Turn towards it and step up
// until it lies where a pick-place box would (ahead and to the hand's side), take it as the box,
// back away and turn back, step towards the bowl until the cup's mouth, tipped inwards by the
// wrist, is over it; pour, hold, straighten (docs/sim.md "Generated demonstrations").
ExpertPlan plan_pour(const TaskLayout& layout, const ExpertOptions& o, Rng& rng) {
  Timeline tl{rng, o, {}, {}, {}};
  // torso_link in the world for a pelvis height: the robot stands at o.pelvis_height_m, grasps
  // at pour_grasp_pelvis_m, carries and pours at the loco map's top height.
  auto torso_at = [&](double pelvis_m) -> Eigen::Vector3d {
    return Eigen::Vector3d(0, 0, pelvis_m) + body().pelvis_to_torso;
  };
  const double carry_pelvis_m = o.loco.height_max;
  const TaskObject& cup = object(layout, "cup");
  const double side = cup.pos[1] >= 0 ? 1.0 : -1.0;  // +1: the cup to the left, the left hand
  const int arm = side > 0 ? 0 : 1;
  const double inward = -side;
  // Where the cup is to lie in the robot's frame when the hand takes it (pelvis axes, m).
  const double take_ahead = o.pour_take_ahead_m, take_side = o.pour_take_side_m;
  const double cup_distance = std::hypot(cup.pos[0], cup.pos[1]);
  const double step_m =
      std::max(0.0, std::sqrt(std::max(0.0, cup_distance * cup_distance - take_side * take_side)) -
                        take_ahead);
  const double turn_rad =
      std::atan2(cup.pos[1], cup.pos[0]) - side * std::atan2(take_side, step_m + take_ahead);
  const Eigen::Vector3d cup_taken(take_ahead, side * take_side, cup.pos[2]);
  const double grasp_in_dy = tl.vary(0, -0.004, 0.004);
  const double grasp_ahead = o.pour_grasp_ahead_m + tl.vary(0, -0.005, 0.005);
  const Eigen::Vector3d grasp(grasp_ahead, inward * (o.pour_grasp_inward_m + grasp_in_dy),
                              -o.pour_grasp_above_m);
  // The grasp in the world and in torso_link with the pelvis lowered.
  const Eigen::Vector3d grasp_w = cup_taken - grasp;
  const Eigen::Vector3d ee_grasp = grasp_w - torso_at(o.pour_grasp_pelvis_m);
  const Eigen::Vector3d up(0, 0, 1);
  const double lift = o.pour_lift_m + tl.vary(0, -0.005, 0.005);
  const Eigen::Vector3d neutral = body().ee_neutral[arm];
  const Eigen::Quaterniond level = about_z(0);
  // The pour: the wrist rolls about forward, the cup's top inwards.
  const Eigen::Quaterniond tipped(
      Eigen::AngleAxisd(side * o.pour_tilt_rad, Eigen::Vector3d::UnitX()));
  // At the bowl: the cup's centre (upright, lifted) at cup_at_bowl in the robot's frame, and the
  // robot stepped so that the cup's centre plus where the balls fall from it is over the bowl.
  const Eigen::Vector3d cup_at_bowl(o.pour_at_ahead_m, side * o.pour_at_side_m,
                                    cup.pos[2] + lift + o.pour_raise_m);
  const Eigen::Vector3d fall(o.pour_fall_ahead_m, inward * o.pour_fall_inward_m, 0);
  const double to_bowl_x =
                   layout.bowl_center[0] - (cup_at_bowl.x() + fall.x()) + tl.vary(0, -0.006, 0.006),
               to_bowl_y =
                   layout.bowl_center[1] - (cup_at_bowl.y() + fall.y()) + tl.vary(0, -0.006, 0.006);
  const Eigen::Vector3d ee_at_bowl = cup_at_bowl - torso_at(carry_pelvis_m) - grasp;

  // The hand steps up held outwards of its rest, beside the cup's path (its thumb, across the
  // palm, would sweep the cup), goes up beside the cup, in over the grasp pour_approach_m above
  // it, and comes down onto it as the robot crouches to the grasp height (the end-effector at
  // the cup's centre height is below what the arm reaches with the pelvis at the stand height).
  // From the side at the cup's height the hand pushed the cup 2-4 cm (measured).
  const Eigen::Vector3d out(0, side * o.pour_step_outward_m, 0);
  const Eigen::Vector3d beside = neutral + out;
  const double approach = o.pour_approach_m + tl.vary(0, -0.005, 0.005);
  const Eigen::Vector3d over = grasp_w + approach * up - torso_at(o.pelvis_height_m);
  const Eigen::Vector3d beside_high(beside.x(), beside.y(), over.z());
  tl.keys.push_back({tl.t, neutral, level, 0});
  tl.walk(0, 0, turn_rad);                     // turn to the cup, the hand at rest
  tl.at(0.8, beside, level, 0);                // out of the cup's way
  tl.at(0.3, beside, level, 0);                // (the arm follows)
  tl.walk(step_m, 0, 0);                       // step up: the cup beside the hand
  tl.at(0.8, beside_high, level, 0);           // up beside it, above its rim
  tl.at(1.0, over, level, 0);                  // over the grasp
  tl.set_height(o.pour_grasp_pelvis_m);        // crouch as the hand comes down
  tl.at(1.5, ee_grasp, level, 0);              // down around the cup
  tl.at(0.4, ee_grasp, level, 0);              // settle
  tl.at(0.7, ee_grasp, level, 1);              // close
  tl.at(0.3, ee_grasp, level, 1);              // hold
  tl.at(1.0, ee_grasp + lift * up, level, 1);  // lift it off the stand
  tl.set_height(carry_pelvis_m);               // stand up again with it
  tl.at(0.6, ee_grasp + lift * up, level, 1);
  tl.walk(-step_m, 0, 0);             // back away
  tl.walk(0, 0, -turn_rad);           // turn back to the table
  tl.walk(to_bowl_x, to_bowl_y, 0);   // step to the bowl
  tl.at(1.0, ee_at_bowl, level, 1);   // the cup beside the bowl, high
  tl.at(1.5, ee_at_bowl, tipped, 1);  // tip it
  tl.at(2.0, ee_at_bowl, tipped, 1);  // hold while the balls roll out
  tl.at(1.0, ee_at_bowl, level, 1);   // straighten
  const double release_s = tl.t + 0.3, save_s = tl.t + 0.6, end_s = tl.t + 1.2;
  ExpertPlan plan = to_trace(tl, arm, rng, o, release_s, save_s, end_s);
  std::ostringstream d;
  d.precision(3);
  d << plan.arm << " hand: cup at " << cup.pos[0] << ", " << cup.pos[1] << "; turn " << turn_rad
    << " rad, step " << step_m << " m; bowl " << layout.bowl_center[0] << ", "
    << layout.bowl_center[1] << ", stepped " << to_bowl_x << ", " << to_bowl_y << " m; "
    << key_times(tl.keys) << " s; saved at " << save_s << " s";
  plan.steps = d.str();
  return plan;
}

}  // namespace

ExpertPlan plan_expert(const TaskLayout& layout, const ExpertOptions& o) {
  o.validate();
  Rng rng(o.seed ^ (layout.seed * 0x9e3779b97f4a7c15ULL));
  return layout.kind == TaskKind::kPourOv ? plan_pour(layout, o, rng)
                                          : plan_pick_place(layout, o, rng);
}

}  // namespace omnidp::sim::tasks
