#pragma once
// One 7-joint arm as a serial chain from torso_link to its end-effector: FK and the geometric
// Jacobian, allocation-free (for the IK hot path).

#include <Eigen/Geometry>
#include <array>

#include "omnidp/robot/robot_model.hpp"

namespace omnidp::robot {

enum class Arm { kLeft, kRight };

using ArmVector = Eigen::Matrix<double, 7, 1>;    // shoulder pitch .. wrist yaw [rad]
using ArmJacobian = Eigen::Matrix<double, 6, 7>;  // rows: linear [m/rad], angular [rad/rad]

struct ArmChain {
  Arm arm = Arm::kLeft;
  std::array<int, 7> joints{};  // episode indices (15..21 or 22..28)
  std::array<Eigen::Isometry3d, 7>
      prev_T_joint;                     // joint frame in the previous one (first: in torso)
  std::array<Eigen::Vector3d, 7> axis;  // in each joint frame
  Eigen::Isometry3d wrist_T_ee = Eigen::Isometry3d::Identity();  // ee in the wrist_yaw link
  ArmVector lower, upper;                                        // joint limits [rad]

  /// The chain torso_link → {left,right}_wrist_yaw_link → ee offset (in the wrist_yaw frame).
  /// Throws std::runtime_error if the model has no such chain of exactly 7 revolute joints.
  static ArmChain make(const RobotModel& model, Arm arm,
                       const Eigen::Vector3d& ee_offset_m = Eigen::Vector3d(0.05, 0, 0));
};

/// End-effector pose in torso_link and, if `jacobian` is given, the geometric Jacobian in
/// torso_link coordinates (linear velocity of the ee point, angular velocity).
void arm_forward(const ArmChain& chain, const ArmVector& q, Eigen::Isometry3d& torso_T_ee,
                 ArmJacobian* jacobian = nullptr);

}  // namespace omnidp::robot
