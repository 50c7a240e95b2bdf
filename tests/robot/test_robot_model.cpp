#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/robot/robot_model.hpp"

using namespace omnidp::robot;

namespace {
Eigen::Vector3d position(const RobotModel& m, const KinematicsData& d, const char* link) {
  return d.root_T_link[m.require_link(link)].translation();
}
std::vector<double> random_q(const RobotModel& m, std::mt19937& rng) {
  std::vector<double> q;
  for (const auto& j : m.joints())
    q.push_back(std::uniform_real_distribution<>(j.lower, j.upper)(rng));
  return q;
}
}  // namespace

TEST(RobotModel, JointTableComesFromTheUrdfInEpisodeOrder) {
  const RobotModel& m = RobotModel::g1();
  ASSERT_EQ(m.joints().size(), 43u);
  // The contract's order (docs/format.md): legs, waist, left arm, right arm, left hand, right hand.
  const std::pair<int, const char*> spots[] = {
      {0, "left_hip_pitch_joint"},       {5, "left_ankle_roll_joint"},
      {6, "right_hip_pitch_joint"},      {12, "waist_yaw_joint"},
      {14, "waist_pitch_joint"},         {15, "left_shoulder_pitch_joint"},
      {21, "left_wrist_yaw_joint"},      {22, "right_shoulder_pitch_joint"},
      {28, "right_wrist_yaw_joint"},     {29, "left_hand_thumb_0_joint"},
      {32, "left_hand_middle_0_joint"},  {34, "left_hand_index_0_joint"},
      {36, "right_hand_thumb_0_joint"},  {39, "right_hand_index_0_joint"},
      {41, "right_hand_middle_0_joint"}, {42, "right_hand_middle_1_joint"}};
  for (auto [i, name] : spots) EXPECT_EQ(m.joints()[i].name, name) << i;
  const auto names = m.joint_names();
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 43u);
  const JointInfo& knee = m.joints()[3];
  EXPECT_DOUBLE_EQ(knee.lower, -0.087267);
  EXPECT_DOUBLE_EQ(knee.upper, 2.8798);
  EXPECT_DOUBLE_EQ(knee.effort, 139);
  const JointInfo& wrist = m.joints()[m.joint_index("right_wrist_yaw_joint")];
  EXPECT_DOUBLE_EQ(wrist.upper, 1.614429558);
  EXPECT_DOUBLE_EQ(m.joints()[m.joint_index("right_hand_thumb_1_joint")].upper, 0.72431163);
  EXPECT_EQ(m.joint_index("right_hand_index_0_joint"), 39);
  EXPECT_GE(m.link_index("mid360_link"), 0);
  EXPECT_EQ(m.link_index("nope"), -1);
}

TEST(RobotModel, ZeroConfigurationMatchesHandComputedPoses) {
  const RobotModel& m = RobotModel::g1();
  KinematicsData d;
  forward_kinematics(m, std::vector<double>(43, 0.0), d);
  // Sums of the joint origins along each chain (all rotations identity but small roll/pitch).
  EXPECT_TRUE(position(m, d, "torso_link").isApprox(Eigen::Vector3d(-0.0039635, 0, 0.044), 1e-9));
  EXPECT_NEAR((position(m, d, "mid360_link") - Eigen::Vector3d(-0.00368, 0.00003, 0.46018)).norm(),
              0, 2e-5);
  EXPECT_NEAR(
      (position(m, d, "left_wrist_yaw_link") - Eigen::Vector3d(0.19977, 0.14866, 0.09523)).norm(),
      0, 2e-5);
  EXPECT_NEAR(
      (position(m, d, "right_wrist_yaw_link") - Eigen::Vector3d(0.19977, -0.14866, 0.09523)).norm(),
      0, 2e-5);
  EXPECT_NEAR(
      (position(m, d, "left_hand_palm_link") - Eigen::Vector3d(0.24127, 0.15165, 0.09523)).norm(),
      0, 2e-5);
}

TEST(RobotModel, WaistYawRotatesTheUpperBodyAboutThePelvisZ) {
  const RobotModel& m = RobotModel::g1();
  std::vector<double> q(43, 0.0);
  q[m.joint_index("waist_yaw_joint")] = std::numbers::pi / 2;
  KinematicsData d;
  forward_kinematics(m, q, d);
  // (x, y, z) -> (-y, x, z): mid360 at (-0.00368, 0.00003, 0.46018) goes to (-0.00003, -0.00368,
  // ...).
  EXPECT_NEAR((position(m, d, "mid360_link") - Eigen::Vector3d(-0.00003, -0.00368, 0.46018)).norm(),
              0, 2e-5);
  EXPECT_NEAR(
      (position(m, d, "left_wrist_yaw_link") - Eigen::Vector3d(-0.14866, 0.19977, 0.09523)).norm(),
      0, 2e-5);
  // Legs do not move.
  KinematicsData d0;
  forward_kinematics(m, std::vector<double>(43, 0.0), d0);
  EXPECT_TRUE(
      position(m, d, "left_ankle_roll_link").isApprox(position(m, d0, "left_ankle_roll_link")));
}

TEST(RobotModel, BadUrdfIsAClearError) {
  EXPECT_THROW(RobotModel::parse("<robot name='x'><link name='a'/><joint/></robot>", "bad.urdf"),
               std::runtime_error);
  try {
    RobotModel::load("/nonexistent/g1.urdf");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/g1.urdf: cannot open"), std::string::npos);
  }
  KinematicsData d;
  EXPECT_THROW(forward_kinematics(RobotModel::g1(), std::vector<double>(7, 0.0), d),
               std::invalid_argument);
}

TEST(ArmKinematics, ChainMatchesTreeForwardKinematics) {
  const RobotModel& m = RobotModel::g1();
  std::mt19937 rng(4);
  for (Arm arm : {Arm::kLeft, Arm::kRight}) {
    const ArmChain c = ArmChain::make(m, arm);
    EXPECT_EQ(c.joints[0], arm == Arm::kLeft ? 15 : 22);
    EXPECT_EQ(c.joints[6], arm == Arm::kLeft ? 21 : 28);
    for (int trial = 0; trial < 50; ++trial) {
      const auto q = random_q(m, rng);
      KinematicsData d;
      forward_kinematics(m, q, d);
      const int torso = m.require_link("torso_link");
      const int wrist =
          m.require_link(arm == Arm::kLeft ? "left_wrist_yaw_link" : "right_wrist_yaw_link");
      const Eigen::Isometry3d want =
          relative_pose(m, d, torso, wrist) * Eigen::Translation3d(0.05, 0, 0);
      ArmVector qa;
      for (int i = 0; i < 7; ++i) qa[i] = q[c.joints[i]];
      Eigen::Isometry3d got;
      arm_forward(c, qa, got);
      ASSERT_TRUE(got.isApprox(want, 1e-12));
    }
  }
}

TEST(ArmKinematics, JacobianMatchesFiniteDifferences) {
  const RobotModel& m = RobotModel::g1();
  std::mt19937 rng(8);
  for (Arm arm : {Arm::kLeft, Arm::kRight}) {
    const ArmChain c = ArmChain::make(m, arm);
    for (int trial = 0; trial < 50; ++trial) {
      ArmVector q;
      for (int i = 0; i < 7; ++i)
        q[i] = std::uniform_real_distribution<>(c.lower[i], c.upper[i])(rng);
      Eigen::Isometry3d t;
      ArmJacobian j;
      arm_forward(c, q, t, &j);
      const double h = 1e-6;
      for (int i = 0; i < 7; ++i) {
        ArmVector qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        Eigen::Isometry3d tp, tm;
        arm_forward(c, qp, tp);
        arm_forward(c, qm, tm);
        const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
        const Eigen::AngleAxisd w(tp.linear() * tm.linear().transpose());
        const Eigen::Vector3d omega = w.axis() * w.angle() / (2 * h);
        ASSERT_LT((j.block<3, 1>(0, i) - v).norm(), 1e-7) << "joint " << i;
        ASSERT_LT((j.block<3, 1>(3, i) - omega).norm(), 1e-7) << "joint " << i;
      }
    }
  }
}
