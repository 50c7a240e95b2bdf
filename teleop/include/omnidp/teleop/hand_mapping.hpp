#pragma once
// Controller trigger/thumb -> 7 Dex3-1 joint targets per hand, within the URDF limits.

#include <array>

#include "omnidp/robot/robot_model.hpp"
#include "omnidp/robot/robot_state.hpp"
#include "omnidp/xr/xr_types.hpp"

namespace omnidp::teleop {

using HandTargets = std::array<double, 7>;  // Dex3 motor order [rad]

/// Map (docs/teleop.md): the trigger closes the index and middle fingers from open (0) to their
/// flexion limit and bends thumb joints 1-2 toward theirs; the thumb sensor swings thumb joint 0
/// into opposition. The flexion limit of each joint is the end of its range farther from zero,
/// read from the URDF, so both hands' mirrored ranges work unchanged.
class HandMapping {
 public:
  /// `hand` is robot::Hand::kLeft or kRight; limits from joints 29..35 or 36..42 of `model`.
  HandMapping(const robot::RobotModel& model, robot::Hand hand);
  HandTargets map(const xr::XrController& controller) const;
  const HandTargets& lower() const { return lower_; }
  const HandTargets& upper() const { return upper_; }

 private:
  robot::Hand hand_;
  HandTargets lower_{}, upper_{}, closed_{};
};

}  // namespace omnidp::teleop
