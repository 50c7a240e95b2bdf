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

// One key of the active hand: the wrist (end-effector) target in torso_link, its turn about z
// from the engage orientation, the trigger.
struct Key {
  double t;
  Eigen::Vector3d ee;
  double yaw;
  double trigger;
};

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
}

ExpertPlan plan_expert(const TaskLayout& layout, const ExpertOptions& o) {
  o.validate();
  if (layout.kind != TaskKind::kPickPlace)
    throw std::invalid_argument("expert: no scripted plan for task " + to_text(layout.kind) +
                                " yet (pick-place only)");
  Rng rng(o.seed ^ (layout.seed * 0x9e3779b97f4a7c15ULL));
  auto vary = [&](double nominal, double lo, double hi) {
    return o.vary ? rng.uniform(lo, hi) : nominal;
  };
  const Body& b = body();
  const Eigen::Vector3d torso_in_world =
      Eigen::Vector3d(0, 0, o.pelvis_height_m) + b.pelvis_to_torso;
  auto to_torso = [&](double x, double y, double z) -> Eigen::Vector3d {
    return Eigen::Vector3d(x, y, z) - torso_in_world;
  };

  const TaskObject* box = nullptr;
  for (const auto& obj : layout.objects)
    if (obj.name == "box") box = &obj;
  if (!box) throw std::invalid_argument("expert: the pick-place layout has no box");
  const bool right = box->pos[1] < 0;
  const int arm = right ? 1 : 0;
  const double inward = right ? 1.0 : -1.0;  // +y is towards the middle for the right hand
  // The box's faces as seen by the hand: its yaw folded into ±45°, then what the wrist turns.
  double yaw = std::remainder(box->yaw, kPi / 2);
  yaw = std::clamp(yaw, -0.35, 0.35);
  // The object's centre in the grasp, from the end-effector (measured in the simulator: the
  // box lifts with the centre 5-7 cm ahead and 3-5 cm inwards; docs/sim.md).
  const Eigen::Vector3d grasp(vary(0.06, 0.055, 0.065), inward * vary(0.038, 0.033, 0.043), 0);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d box_c = to_torso(box->pos[0], box->pos[1], box->pos[2]);
  const Eigen::Vector3d ee_grasp = box_c - turn * grasp;
  // Put down over the zone's centre (a little off, as a person would), pressed 8 mm into the
  // table: the arm sags and the IK misses by up to 1 cm, and a box let go above the table falls
  // and is knocked by the opening fingers. 1.5 cm short of the centre: the thumb, straightening
  // as the hand opens, pushes the box 1-4 cm inwards (measured).
  const Eigen::Vector3d place_c = to_torso(
      layout.zone_center[0] + vary(0, -0.005, 0.005),
      layout.zone_center[1] - inward * 0.015 + vary(0, -0.005, 0.005), box->pos[2] - 0.008);
  const Eigen::Vector3d ee_place = place_c - turn * grasp;
  const Eigen::Vector3d up(0, 0, 1);
  const double approach = vary(0.11, 0.095, 0.125), lift = vary(0.06, 0.05, 0.07);
  const Eigen::Vector3d neutral = b.ee_neutral[arm];

  std::vector<Key> keys;
  double t = 1.0;  // engaged at 0.8 s, still until 1.0 s
  auto at = [&](double nominal_s, const Eigen::Vector3d& ee, double y, double trig) {
    t += nominal_s * vary(1.0, 0.85, 1.2);
    keys.push_back({t, ee, y, trig});
  };
  keys.push_back({t, neutral, 0, 0});
  // Up first, then across: at rest the fingers lie beside the box at about its height, and a
  // straight line to above it sweeps them through it (measured: most scripted failures were a box
  // tipped in the first second of the approach).
  auto above_rest = [&](double z) -> Eigen::Vector3d {
    return {neutral.x(), neutral.y(), std::max(neutral.z(), z + approach)};
  };
  at(0.8, above_rest(ee_grasp.z()), 0, 0);    // up from rest
  at(1.2, ee_grasp + approach * up, yaw, 0);  // over the box
  at(1.2, ee_grasp, yaw, 0);                  // down around it
  at(0.3, ee_grasp, yaw, 0);                  // settle
  at(0.7, ee_grasp, yaw, 1);                  // close
  at(0.3, ee_grasp, yaw, 1);                  // hold
  at(1.0, ee_grasp + lift * up, yaw, 1);      // lift
  at(1.5, ee_place + lift * up, yaw, 1);      // carry over the zone
  at(1.0, ee_place, yaw, 1);                  // lower
  at(0.6, ee_place, yaw, 0);                  // release
  // Out of the grasp sideways (palm away from the box) before going up: straight up, the
  // opened fingers and thumb drag the box along.
  const Eigen::Vector3d away(0, -inward * 0.045, 0);
  at(0.8, ee_place + away, yaw, 0);
  at(0.8, ee_place + away + approach * up, yaw, 0);  // up
  at(1.0, above_rest(ee_place.z()), 0, 0);  // back above the rest pose (not through the placed box)
  at(0.6, neutral, 0, 0);                   // down to it
  const double release_s = t + 0.3, save_s = t + 0.6, end_s = t + 1.2;

  // Controller poses: OpenXR axes relative to the head. The engage pose is c0 with the
  // identity orientation; a wrist displacement d (robot axes) is the controller's, B^T d.
  const Eigen::Matrix3d B = xr::robot_from_openxr();
  const Eigen::Vector3d c0[2] = {{-0.20, -0.30, -0.30}, {0.20, -0.30, -0.30}};
  double phase[6];
  for (double& p : phase) p = vary(0, 0, 2 * kPi);
  ExpertPlan plan;
  plan.arm = right ? "right" : "left";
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
    const double y = a.yaw + u * (c.yaw - a.yaw);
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
        ctl.head_T_controller.orientation = Eigen::Quaterniond(
            B.transpose() * Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()).toRotationMatrix() * B);
        ctl.trigger = trig;
        ctl.grip = s >= 0.8 && s <= release_s ? 1.0 : 0.0;
      }
    }
    f.left.button_lower = (s >= 0.3 && s < 0.45) || (s >= save_s && s < save_s + 0.15);  // X
    plan.trace.frames.push_back(f);
  }
  std::ostringstream d;
  d.precision(3);
  d << plan.arm << " hand: box at " << box->pos[0] << ", " << box->pos[1] << " (yaw " << box->yaw
    << ", grasped at " << yaw << "), zone " << layout.zone_center[0] << ", "
    << layout.zone_center[1] << "; keys at";
  for (const auto& k : keys) d << " " << k.t;
  d << " s; saved at " << save_s << " s";
  plan.steps = d.str();
  return plan;
}

}  // namespace omnidp::sim::tasks
