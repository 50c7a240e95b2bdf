#include "omnidp/xr/xr_types.hpp"

namespace omnidp::xr {

Eigen::Isometry3d XrPose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = orientation.normalized().toRotationMatrix();
  t.translation() = position;
  return t;
}

Eigen::Matrix3d robot_from_openxr() {
  Eigen::Matrix3d b;
  // robot x = −xr z (forward), robot y = −xr x (left), robot z = xr y (up)
  b << 0, 0, -1, -1, 0, 0, 0, 1, 0;
  return b;
}

Eigen::Isometry3d to_robot_axes(const Eigen::Isometry3d& p) {
  const Eigen::Matrix3d b = robot_from_openxr();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = b * p.linear() * b.transpose();
  out.translation() = b * p.translation();
  return out;
}

}  // namespace omnidp::xr
