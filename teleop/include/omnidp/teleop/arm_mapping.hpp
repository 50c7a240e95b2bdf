#pragma once
// SE(3) mapping from a controller (relative to the headset) to a wrist target in torso_link,
// with calibration, scale and a clutch (pure, no I/O).

#include <Eigen/Geometry>
#include <optional>

#include "omnidp/teleop/xr_types.hpp"

namespace omnidp::teleop {

struct ArmMappingOptions {
  double scale = 1.0;            // operator hand motion -> robot wrist motion (position only)
  double engage_grip = 0.6;      // grip above this engages the clutch
  double release_grip = 0.4;     // ... below this releases it (hysteresis)
  void validate() const;
};

/// One arm. While engaged, the target moves with the controller relative to where both were at
/// the moment of engagement:
///   p* = p_anchor + scale · (p_c − p_c,anchor),   R* = (R_c · R_c,anchorᵀ) · R_anchor
/// (all in robot axes, controller relative to the head; the head frame is taken as torso_link's
/// orientation). Released, the target stays where it was. Re-engaging re-anchors, so neither
/// releasing nor re-engaging moves the arm.
class ArmMapping {
 public:
  explicit ArmMapping(const ArmMappingOptions& options = {});
  /// Sets the robot's neutral wrist pose (torso_link), the target until first engagement.
  void calibrate(const Eigen::Isometry3d& torso_T_wrist_neutral);
  /// Advances with one controller sample; returns the wrist target in torso_link.
  const Eigen::Isometry3d& update(const XrController& controller);
  bool engaged() const { return engaged_; }
  const Eigen::Isometry3d& target() const { return target_; }

 private:
  ArmMappingOptions options_;
  bool engaged_ = false;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d anchor_target_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d anchor_controller_ = Eigen::Isometry3d::Identity();
};

}  // namespace omnidp::teleop
