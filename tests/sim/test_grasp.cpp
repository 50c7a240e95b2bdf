// Grasping by contact and friction: the G1's Dex3-1 hand in MuJoCo lifts a box held between its
// palm, thumb and fingers (no weld, no assist), and the scripted expert's plan is what it says.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/mujoco_world.hpp"
#include "omnidp/sim/tasks/expert.hpp"
#include "omnidp/sim/tasks/task.hpp"
#include "omnidp/teleop/arm_ik.hpp"
#include "omnidp/teleop/hand_mapping.hpp"
#include "omnidp/xr/xr_types.hpp"

using namespace omnidp;

namespace {

std::string scene(double top_z, const Eigen::Vector3d& box, double half) {
  std::ostringstream s;
  s << "<scene><geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\"/>"
    << "<body name=\"table\" pos=\"0.52 0 " << top_z / 2
    << "\"><geom name=\"table_top\" type=\"box\" size=\"0.30 0.6 " << top_z / 2 << "\"/></body>"
    << "<body name=\"box\" pos=\"" << box.x() << " " << box.y() << " " << box.z()
    << "\"><freejoint/><geom type=\"box\" size=\"" << half << " " << half << " " << half
    << "\" mass=\"0.12\" friction=\"1.2 0.01 0.001\"/></body></scene>";
  return s.str();
}

// Closes the right hand on a box whose centre is `grasp` from the end-effector (torso axes),
// then lifts the hand by 8 cm, then the base (pelvis) by `base_rise_m` in 1 s; returns how far
// the box rose [m].
double lift_with_grasp(const Eigen::Vector3d& grasp, bool close, double base_rise_m = 0,
                       bool base_on_joints = true) {
  const auto& m = robot::RobotModel::g1();
  const auto chain = robot::ArmChain::make(m, robot::Arm::kRight);
  teleop::ArmIk ik(chain);
  Eigen::Isometry3d ee0;
  robot::arm_forward(chain, robot::ArmVector::Zero(), ee0);
  const double pelvis = 0.74, half = 0.025;
  std::vector<double> zero(m.joints().size(), 0.0);
  robot::KinematicsData kd;
  robot::forward_kinematics(m, zero, kd);
  const Eigen::Vector3d torso =
      Eigen::Vector3d(0, 0, pelvis) +
      kd.root_T_link[static_cast<size_t>(m.require_link("torso_link"))].translation();
  const Eigen::Vector3d ee(0.25, -0.16, torso.z() + 0.03);  // world
  const Eigen::Vector3d box = ee + grasp;
  sim::WorldOptions wo;
  wo.scene_xml = scene(box.z() - half, box, half);
  wo.base_on_joints = base_on_joints;
  sim::World w(wo);
  w.set_base_height(pelvis);
  auto solve = [&](const Eigen::Vector3d& p) {
    Eigen::Isometry3d t = ee0;
    t.translation() = p - torso;
    return ik.solve_from_anywhere(t, 16, 1).q;
  };
  const auto above = solve(ee + Eigen::Vector3d(0, 0, 0.07)), at = solve(ee),
             lifted = solve(ee + Eigen::Vector3d(0, 0, 0.08));
  teleop::HandMapping hands(m, robot::Hand::kRight);
  xr::XrController open, closed;
  closed.trigger = close ? 1.0 : 0.0;
  const auto hand_open = hands.map(open), hand_closed = hands.map(closed);
  auto box_z = [&] {
    for (const auto& b : w.free_bodies())
      if (b.name == "box") return b.pos[2];
    return std::nan("");
  };
  auto move = [&](double seconds, const robot::ArmVector& a, const robot::ArmVector& b,
                  const teleop::HandTargets& ha, const teleop::HandTargets& hb, double rise_m = 0) {
    const int n = static_cast<int>(seconds / 0.002);
    for (int k = 0; k < n; ++k) {
      const double s = std::min(1.0, (k + 1.0) / (0.7 * n));
      if (rise_m != 0) w.set_base_height(pelvis + rise_m * s * s * (3 - 2 * s));
      const robot::ArmVector q = a + s * (b - a);
      for (int i = 0; i < 7; ++i) w.set_target(22 + i, {q[i], 0, 0, 80, 3, true, 1.0});
      for (int i = 0; i < 7; ++i)
        w.set_target(36 + i, {ha[i] + s * (hb[i] - ha[i]), 0, 0, 2, 0.1, true, 1.0});
      w.step();
    }
  };
  const double z0 = box_z();
  move(1.5, robot::ArmVector::Zero(), above, hand_open, hand_open);
  move(1.5, above, at, hand_open, hand_open);
  move(1.0, at, at, hand_open, hand_closed);
  move(1.5, at, lifted, hand_closed, hand_closed);
  move(1.0, lifted, lifted, hand_closed, hand_closed);
  if (base_rise_m != 0) {
    move(1.0, lifted, lifted, hand_closed, hand_closed, base_rise_m);
    move(1.0, lifted, lifted, hand_closed, hand_closed);
  }
  return box_z() - z0;
}

}  // namespace

// The grasp the expert uses (centre 5-7 cm ahead of the end-effector, 3-5 cm inwards) holds the
// box by friction alone; with the hand left open the same motion does not lift it.
TEST(DexGrasp, LiftsABoxByFriction) {
  for (double gx : {0.055, 0.065})
    for (double gy : {0.033, 0.043}) {
      const double rise = lift_with_grasp({gx, gy, 0}, true);
      EXPECT_GT(rise, 0.035) << "grasp " << gx << ", " << gy;
    }
  EXPECT_LT(lift_with_grasp({0.06, 0.038, 0}, false), 0.01) << "an open hand lifted the box";
}

// What the hand holds moves with the robot's body: the pelvis rising 6 cm lifts the held box
// 6 cm more. (On a mocap base, whose motion MuJoCo gives contacts no velocity, friction cannot
// carry it: the box fell from the grip — docs/sim.md "The base".)
TEST(DexGrasp, CarriesTheBoxAsTheBodyRises) {
  const double arm_only = lift_with_grasp({0.06, 0.038, 0}, true);
  const double with_body = lift_with_grasp({0.06, 0.038, 0}, true, 0.06);
  EXPECT_GT(arm_only, 0.035);
  EXPECT_GT(with_body, arm_only + 0.05) << "the box did not rise with the body: " << with_body;
}

TEST(Expert, PlanIsSeededAndDrivesTheHandOnTheBoxSide) {
  using namespace sim::tasks;
  for (uint64_t seed : {0u, 3u, 8u}) {
    const auto layout = make_layout(TaskKind::kPickPlace, seed);
    ExpertOptions o;
    o.seed = seed;
    const auto a = plan_expert(layout, o), b = plan_expert(layout, o);
    ASSERT_EQ(a.trace.frames.size(), b.trace.frames.size());
    for (size_t k = 0; k < a.trace.frames.size(); k += 50)
      EXPECT_EQ(a.trace.frames[k].right.head_T_controller.position,
                b.trace.frames[k].right.head_T_controller.position);
    const bool right = layout.objects.at(0).pos[1] < 0;
    EXPECT_EQ(a.arm, right ? "right" : "left");
    // X pressed twice (start, save); the active grip held between, the other never.
    int presses = 0;
    bool was = false, other_grip = false, grip = false;
    double max_trigger = 0;
    for (const auto& f : a.trace.frames) {
      if (f.left.button_lower && !was) ++presses;
      was = f.left.button_lower;
      const auto& active = right ? f.right : f.left;
      const auto& idle = right ? f.left : f.right;
      grip = grip || active.grip > 0.6;
      other_grip = other_grip || idle.grip > 0.6;
      max_trigger = std::max(max_trigger, active.trigger);
    }
    EXPECT_EQ(presses, 2);
    EXPECT_TRUE(grip);
    EXPECT_FALSE(other_grip);
    EXPECT_DOUBLE_EQ(max_trigger, 1.0);
    // Frames at the XR rate, times increasing.
    for (size_t k = 1; k < a.trace.frames.size(); ++k)
      ASSERT_GT(a.trace.frames[k].t_ns, a.trace.frames[k - 1].t_ns);
    ExpertOptions other = o;
    other.seed = seed + 1000;
    EXPECT_NE(plan_expert(layout, other).duration_s, a.duration_s) << "no variation";
  }
}

// pour-ov's plan walks: the sticks it holds, put through the session's own loco map at the
// control rate and integrated as the simulator moves its base, bring the robot to where the cup
// lies at the planned take-over point (ahead, to the hand's side), and back to the start; its
// A and B presses crouch the robot to the grasp height for the grasp and stand it up after.
TEST(Expert, PourPlanWalksToWhereTheCupLiesAtTheHandAndBack) {
  using namespace sim::tasks;
  for (uint64_t seed : {1u, 2u, 5u, 11u, 17u, 23u, 29u, 31u}) {
    const auto layout = make_layout(TaskKind::kPourOv, seed);
    ExpertOptions o;
    o.seed = seed;
    const auto plan = plan_expert(layout, o);
    const auto& cup = layout.objects.at(0);
    ASSERT_EQ(cup.name, "cup");
    const double side = cup.pos[1] >= 0 ? 1.0 : -1.0;
    EXPECT_EQ(plan.arm, side > 0 ? "left" : "right");
    teleop::LocoMapping loco(o.loco);
    // Four control steps on each XR frame, counted (not a summed time, whose rounding against
    // the frames' whole-ns stamps put every other frame change a step late).
    constexpr int kStepsPerFrame = 4;
    const double dt = 1.0 / (kStepsPerFrame * o.rate_hz);
    double x = 0, y = 0, yaw = 0, best = 1e9;
    double height_at_close = std::nan(""), lowest = 1e9;
    bool walked = false;
    const size_t steps = plan.trace.frames.size() * kStepsPerFrame;
    for (size_t j = 0; j < steps; ++j) {
      const auto& frame = plan.trace.frames[j / kStepsPerFrame];
      const auto u = loco.update(frame.left, frame.right, dt);
      const auto& hand = side > 0 ? frame.left : frame.right;
      if (std::isnan(height_at_close) && hand.trigger >= 1.0) height_at_close = u.height;
      lowest = std::min(lowest, u.height);
      walked = walked || u.vx != 0 || u.dyaw != 0;
      yaw += u.dyaw * dt;
      x += (std::cos(yaw) * u.vx - std::sin(yaw) * u.vy) * dt;
      y += (std::sin(yaw) * u.vx + std::cos(yaw) * u.vy) * dt;
      // The cup in the robot's frame; closest to the take-over point when the robot stands.
      const double dx = cup.pos[0] - x, dy = cup.pos[1] - y;
      const double ahead = std::cos(yaw) * dx + std::sin(yaw) * dy,
                   left = -std::sin(yaw) * dx + std::cos(yaw) * dy;
      if (u.vx == 0 && u.dyaw == 0)
        best = std::min(best,
                        std::hypot(ahead - o.pour_take_ahead_m, left - side * o.pour_take_side_m));
    }
    EXPECT_TRUE(walked) << "seed " << seed;
    // Crouched to the grasp height when the hand closes, no lower ever, and up again after.
    EXPECT_NEAR(height_at_close, o.pour_grasp_pelvis_m, 0.003) << "seed " << seed;
    EXPECT_GT(lowest, o.pour_grasp_pelvis_m - 0.003) << "seed " << seed;
    EXPECT_NEAR(loco.command().height, o.loco.height_max, 0.003) << "seed " << seed;
    EXPECT_LT(best, 0.001) << "seed " << seed << ": the cup never lay at the take-over point";
    // Back at the start, facing the table, then stepped towards the bowl: no turn left over,
    // the two turns hold the stick for the same whole frames (with the walks' edges anywhere
    // between frames, one frame more or less: 6.9 mrad at 0.5 rad/s).
    EXPECT_NEAR(yaw, 0.0, 1e-6) << "seed " << seed;
    EXPECT_LT(std::hypot(x, y), 0.3) << "seed " << seed;
    const auto again = plan_expert(layout, o);
    ASSERT_EQ(again.trace.frames.size(), plan.trace.frames.size()) << "not seeded";
  }
}

// The controller's displacement from its engage pose is the planned wrist displacement, turned
// into OpenXR axes: at the grasp, the hand is where the box is, less the grasp offset.
TEST(Expert, ControllerDisplacementReachesTheBox) {
  using namespace sim::tasks;
  const auto layout = make_layout(TaskKind::kPickPlace, 2);
  ExpertOptions o;
  o.vary = false;
  const auto plan = plan_expert(layout, o);
  const bool right = plan.arm == "right";
  const auto& first = plan.trace.frames.front();
  const Eigen::Vector3d c0 = (right ? first.right : first.left).head_T_controller.position;
  // The frame where the trigger first reaches 1: the hand closed at the grasp.
  const xr::XrFrame* closed = nullptr;
  for (const auto& f : plan.trace.frames)
    if ((right ? f.right : f.left).trigger >= 1.0) {
      closed = &f;
      break;
    }
  ASSERT_NE(closed, nullptr);
  const Eigen::Vector3d d =
      xr::robot_from_openxr() *
      ((right ? closed->right : closed->left).head_T_controller.position - c0);
  // The wrist's neutral target (zero pose) plus d, in the world, is the box centre less the
  // grasp offset (0.06 ahead, 0.028 inwards, turned by the grasp yaw).
  const auto& m = robot::RobotModel::g1();
  const auto chain = robot::ArmChain::make(m, right ? robot::Arm::kRight : robot::Arm::kLeft);
  Eigen::Isometry3d ee0;
  robot::arm_forward(chain, robot::ArmVector::Zero(), ee0);
  std::vector<double> zero(m.joints().size(), 0.0);
  robot::KinematicsData kd;
  robot::forward_kinematics(m, zero, kd);
  // The pelvis where the simulator stands it (the plan aims in the world from there).
  const Eigen::Vector3d torso =
      Eigen::Vector3d(0, 0, o.pelvis_height_m) +
      kd.root_T_link[static_cast<size_t>(m.require_link("torso_link"))].translation();
  const Eigen::Vector3d hand = torso + ee0.translation() + d;
  const auto& box = layout.objects.at(0);
  const double yaw = std::clamp(std::remainder(box.yaw, M_PI / 2), -0.35, 0.35);
  const Eigen::Vector3d offset = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                 Eigen::Vector3d(0.06, right ? 0.028 : -0.028, 0);
  const Eigen::Vector3d expected = Eigen::Vector3d(box.pos[0], box.pos[1], box.pos[2]) - offset;
  EXPECT_LT((hand - expected).norm(), 1e-6) << hand.transpose() << " vs " << expected.transpose();
}
