#pragma once
// SE(3) mapping from a controller (relative to the headset) to a wrist target in torso_link,
// with calibration, scale and a clutch (pure, no I/O).

#include <Eigen/Geometry>
#include <optional>

#include "omnidp/xr/xr_types.hpp"

namespace omnidp::teleop {

struct ArmMappingOptions {
  double scale = 1.0;         // operator hand motion -> robot wrist motion (position only)
  double engage_grip = 0.6;   // grip above this engages the clutch
  double release_grip = 0.4;  // ... below this releases it (hysteresis)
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
  const Eigen::Isometry3d& update(const xr::XrController& controller);
  bool engaged() const { return engaged_; }
  const Eigen::Isometry3d& target() const { return target_; }

 private:
  ArmMappingOptions options_;
  bool engaged_ = false;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d anchor_target_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d anchor_controller_ = Eigen::Isometry3d::Identity();
};

/// Bounds on what a person can do: a pose outside them is a tracking glitch (a controller
/// reported kilometres away, a head that teleports) and counts as tracking lost, so the arm
/// holds instead of being dragged to its reach limit.
struct TrackingGateOptions {
  double max_controller_from_head_m = 1.5;  // a hand farther than this from the headset [m]
  double max_head_from_origin_m = 20.0;     // the headset farther than this from the XR origin [m]
  double max_speed_m_s = 10.0;              // faster than a person moves a hand or the head [m/s]
  double jitter_m = 0.05;  // slack on the speed bound for closely spaced samples [m]
  void validate() const;
};

/// One tracked pose stream (the head, or one controller relative to it). Pure, no I/O.
/// A pose is plausible when it lies within the workspace bound and is within
/// max_speed · dt + jitter of the last plausible pose; rejected poses never become the reference,
/// so a glitch that ends lets tracking resume where it was.
class TrackingGate {
 public:
  TrackingGate(double max_distance_m, const TrackingGateOptions& options = {});
  /// `pose` at host time `t_ns`; an invalid pose is neither plausible nor remembered.
  bool plausible(const xr::XrPose& pose, int64_t t_ns);
  uint64_t rejected() const { return rejected_; }

 private:
  double max_distance_m_;
  TrackingGateOptions options_;
  bool has_last_ = false;
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();
  int64_t last_t_ns_ = 0;
  uint64_t rejected_ = 0;
};

}  // namespace omnidp::teleop
