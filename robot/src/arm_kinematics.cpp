#include "omnidp/robot/arm_kinematics.hpp"

#include <stdexcept>

namespace omnidp::robot {

ArmChain ArmChain::make(const RobotModel& model, Arm arm, const Eigen::Vector3d& ee_offset_m) {
  const std::string side = arm == Arm::kLeft ? "left" : "right";
  const int base = model.require_link("torso_link");
  const int tip = model.require_link(side + "_wrist_yaw_link");
  // Walk up from the wrist to the torso collecting the movable joints.
  std::vector<int> path;
  for (int l = tip; l != base; l = model.links()[l].parent) {
    if (l < 0) throw std::runtime_error(side + "_wrist_yaw_link is not below torso_link");
    path.push_back(l);
  }
  std::reverse(path.begin(), path.end());
  ArmChain c;
  c.arm = arm;
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();  // fixed joints folded in
  int k = 0;
  for (int l : path) {
    const LinkInfo& info = model.links()[l];
    pending = pending * info.parent_T_joint;
    if (info.joint < 0) continue;
    if (k >= 7) throw std::runtime_error("the " + side + " arm chain has more than 7 joints");
    c.joints[k] = info.joint;
    c.prev_T_joint[k] = pending;
    c.axis[k] = info.axis;
    c.lower[k] = model.joints()[info.joint].lower;
    c.upper[k] = model.joints()[info.joint].upper;
    pending.setIdentity();
    ++k;
  }
  if (k != 7)
    throw std::runtime_error("the " + side + " arm chain has " + std::to_string(k) +
                             " joints, expected 7");
  c.wrist_T_ee = pending * Eigen::Translation3d(ee_offset_m);
  return c;
}

void arm_forward(const ArmChain& c, const ArmVector& q, Eigen::Isometry3d& torso_T_ee,
                 ArmJacobian* jacobian) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::array<Eigen::Vector3d, 7> origin, axis;
  for (int i = 0; i < 7; ++i) {
    t = t * c.prev_T_joint[i];
    origin[i] = t.translation();
    axis[i] = t.linear() * c.axis[i];
    t.rotate(Eigen::AngleAxisd(q[i], c.axis[i]));
  }
  torso_T_ee = t * c.wrist_T_ee;
  if (!jacobian) return;
  const Eigen::Vector3d p = torso_T_ee.translation();
  for (int i = 0; i < 7; ++i) {
    jacobian->block<3, 1>(0, i) = axis[i].cross(p - origin[i]);
    jacobian->block<3, 1>(3, i) = axis[i];
  }
}

}  // namespace omnidp::robot
