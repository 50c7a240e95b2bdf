#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "omnidp/teleop/arm_mapping.hpp"
#include "omnidp/teleop/hand_mapping.hpp"
#include "omnidp/teleop/loco_mapping.hpp"

using namespace omnidp;
using namespace omnidp::teleop;

namespace {
xr::XrController at(Eigen::Vector3d xr_position, double yaw_about_xr_up = 0, double grip = 1.0) {
  xr::XrController c;
  c.head_T_controller.valid = true;
  c.head_T_controller.position = xr_position;
  c.head_T_controller.orientation = Eigen::AngleAxisd(yaw_about_xr_up, Eigen::Vector3d::UnitY());
  c.grip = grip;
  return c;
}
}  // namespace

TEST(XrAxes, OpenXrForwardRightUpBecomeRobotXMinusYZ) {
  const Eigen::Matrix3d b = xr::robot_from_openxr();
  EXPECT_TRUE((b * Eigen::Vector3d(0, 0, -1)).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE((b * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_TRUE((b * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_NEAR(b.determinant(), 1.0, 1e-12);
}

TEST(XrAxes, ControllerPoseByHand) {
  // 0.3 m ahead, 0.2 m right, 0.1 m below the eyes, turned 90° to the left.
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() << 0.2, -0.1, -0.3;
  p.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Isometry3d r = xr::to_robot_axes(p);
  EXPECT_TRUE(r.translation().isApprox(Eigen::Vector3d(0.3, -0.2, -0.1)));
  // Turning left in OpenXR (about +y) is turning left for the robot (about +z).
  EXPECT_TRUE(r.linear().isApprox(
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
  // The controller's own forward (−z in OpenXR) points along robot +y after that turn.
  EXPECT_TRUE((r.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(ArmMapping, ClutchAnchorsOnEngageAndHoldsOnRelease) {
  ArmMappingOptions o;
  o.scale = 0.5;
  ArmMapping m(o);
  Eigen::Isometry3d neutral = Eigen::Isometry3d::Identity();
  neutral.translation() << 0.25, 0.15, 0.10;
  m.calibrate(neutral);
  // Not engaged: holds the neutral pose whatever the controller does.
  EXPECT_TRUE(m.update(at({1, 1, 1}, 0, 0.0)).isApprox(neutral));
  // Engage at some controller pose: no jump.
  EXPECT_TRUE(m.update(at({0.1, -0.2, -0.3})).isApprox(neutral));
  EXPECT_TRUE(m.engaged());
  // Move 0.2 m forward (OpenXR −z) and turn 30° left: half the motion, the full turn.
  const Eigen::Isometry3d t = m.update(at({0.1, -0.2, -0.5}, std::numbers::pi / 6));
  EXPECT_TRUE(t.translation().isApprox(Eigen::Vector3d(0.35, 0.15, 0.10), 1e-12));
  EXPECT_TRUE(t.linear().isApprox(
      Eigen::AngleAxisd(std::numbers::pi / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));
  // Release (with hysteresis: 0.5 still holds, 0.3 releases) and wander off: the target stays.
  EXPECT_TRUE(m.update(at({0.1, -0.2, -0.5}, std::numbers::pi / 6, 0.5)).isApprox(t));
  EXPECT_TRUE(m.engaged());
  EXPECT_TRUE(m.update(at({0.5, 0.5, 0.5}, 1.0, 0.3)).isApprox(t));
  EXPECT_FALSE(m.engaged());
  // Re-engage far away: still no jump, then motion relative to the new anchor.
  EXPECT_TRUE(m.update(at({0.5, 0.5, 0.5}, 1.0)).isApprox(t));
  const Eigen::Isometry3d u = m.update(at({0.5, 0.7, 0.5}, 1.0));  // 0.2 m up
  EXPECT_TRUE(u.translation().isApprox(t.translation() + Eigen::Vector3d(0, 0, 0.1), 1e-12));
}

TEST(ArmMapping, LostTrackingHoldsAndDisengages) {
  ArmMapping m;
  m.calibrate(Eigen::Isometry3d::Identity());
  m.update(at({0, 0, 0}));
  xr::XrController lost = at({0.3, 0.3, 0.3});
  lost.head_T_controller.valid = false;
  EXPECT_TRUE(m.update(lost).isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(m.engaged());
  xr::XrController nan = at({std::numeric_limits<double>::quiet_NaN(), 0, 0});
  EXPECT_TRUE(m.update(nan).matrix().allFinite());
}

TEST(HandMapping, TriggerClosesWithinTheUrdfLimitsBothHandsMirrored) {
  const auto& model = robot::RobotModel::g1();
  const HandMapping left(model, robot::Hand::kLeft), right(model, robot::Hand::kRight);
  xr::XrController c;
  EXPECT_EQ(left.map(c), (HandTargets{0, 0, 0, 0, 0, 0, 0}));
  c.trigger = 1.0;
  const HandTargets l = left.map(c), r = right.map(c);
  EXPECT_DOUBLE_EQ(l[3], -1.57079632);  // left middle_0 flexes negative
  EXPECT_DOUBLE_EQ(r[3], 1.57079632);   // right index_0 flexes positive
  EXPECT_GT(l[2], 0);
  EXPECT_LT(r[2], 0);
  c.thumb = true;
  EXPECT_GT(left.map(c)[0], 0);
  EXPECT_LT(right.map(c)[0], 0);
  std::mt19937 rng(1);
  for (int k = 0; k < 500; ++k) {
    c.trigger = std::uniform_real_distribution<>(-2, 3)(rng);
    if (k % 50 == 0) c.trigger = std::numeric_limits<double>::quiet_NaN();
    c.thumb = k % 2;
    for (const HandMapping* h : {&left, &right}) {
      const HandTargets q = h->map(c);
      for (int i = 0; i < 7; ++i) {
        ASSERT_TRUE(std::isfinite(q[i]));
        ASSERT_GE(q[i], h->lower()[i]);
        ASSERT_LE(q[i], h->upper()[i]);
      }
    }
  }
}

TEST(LocoMapping, DeadZoneCapsAndRateLimits) {
  EXPECT_EQ(apply_dead_zone(0.1, 0.12), 0.0);
  EXPECT_NEAR(apply_dead_zone(0.56, 0.12), 0.5, 1e-12);
  EXPECT_EQ(apply_dead_zone(-1.5, 0.12), -1.0);
  EXPECT_EQ(apply_dead_zone(std::numeric_limits<double>::quiet_NaN(), 0.12), 0.0);
  LocoMappingOptions o;
  LocoMapping loco(o);
  xr::XrController left, right;
  left.stick = {0.0, 1.0};   // full forward
  right.stick = {1.0, 0.0};  // full right turn
  auto u = loco.update(left, right, 0.1);
  EXPECT_NEAR(u.vx, 0.1, 1e-12);     // 1 m/s² × 0.1 s
  EXPECT_NEAR(u.dyaw, -0.2, 1e-12);  // 2 rad/s² × 0.1 s, turning right
  for (int k = 0; k < 50; ++k) u = loco.update(left, right, 0.1);
  EXPECT_NEAR(u.vx, o.vx_forward_max, 1e-12);
  EXPECT_NEAR(u.dyaw, -o.dyaw_max, 1e-12);
  left.stick = {1.0, -1.0};  // back and right
  for (int k = 0; k < 50; ++k) u = loco.update(left, right, 0.1);
  EXPECT_NEAR(u.vx, -o.vx_backward_max, 1e-12);
  EXPECT_NEAR(u.vy, -o.vy_max, 1e-12);
  EXPECT_NEAR(u.height, o.height_default, 1e-12);
  right.button_lower = true;
  for (int k = 0; k < 100; ++k) u = loco.update(left, right, 0.1);
  EXPECT_NEAR(u.height, o.height_min, 1e-12);
  loco.stop();
  EXPECT_EQ(loco.command().vx, 0.0);
  EXPECT_NEAR(loco.command().height, o.height_min, 1e-12);
}
