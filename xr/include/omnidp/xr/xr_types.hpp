#pragma once
// What the XR headset delivers each frame, in OpenXR conventions (x right, y up, z back): the
// type every XR source (WebXR server, trace player) produces and the teleop mapping consumes.

#include <Eigen/Geometry>
#include <cstdint>

namespace omnidp::xr {

struct XrPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  bool valid = false;  // tracking lost: false
  Eigen::Isometry3d isometry() const;
};

struct XrController {
  XrPose head_T_controller;  // controller pose relative to the headset (OpenXR axes)
  double trigger = 0;        // index trigger 0..1
  double grip = 0;           // squeeze 0..1
  bool thumb = false;        // thumb on the thumbstick / thumb rest
  Eigen::Vector2d stick = Eigen::Vector2d::Zero();  // x: right +, y: forward (pushed up) +; -1..1
  bool button_lower = false;                        // A / X
  bool button_upper = false;                        // B / Y
  bool stick_click = false;                         // thumbstick pressed
};

struct XrFrame {
  int64_t t_ns = 0;     // host receipt [ns]
  XrPose world_T_head;  // headset in the XR world (OpenXR axes)
  XrController left, right;
};

/// Rotation taking OpenXR axes (x right, y up, z back) to robot axes (x forward, y left, z up).
Eigen::Matrix3d robot_from_openxr();

/// A pose given in OpenXR axes re-expressed in robot axes (both the position and the
/// controller's own frame, so the controller's forward −z becomes the robot's +x).
Eigen::Isometry3d to_robot_axes(const Eigen::Isometry3d& openxr_pose);

}  // namespace omnidp::xr
