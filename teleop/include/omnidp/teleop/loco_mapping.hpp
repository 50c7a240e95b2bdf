#pragma once
// Joysticks -> locomotion command u = [vx, vy, dyaw, height] with dead zone, caps and rate limits.

#include <array>

#include "omnidp/g1_layout.hpp"
#include "omnidp/xr/xr_types.hpp"

namespace omnidp::teleop {

struct LocoMappingOptions {
  double dead_zone = 0.12;       // stick magnitude below this is zero (then rescaled)
  double vx_forward_max = 0.5;   // [m/s]
  double vx_backward_max = 0.3;  // [m/s]
  double vy_max = 0.3;           // [m/s]
  double dyaw_max = 0.6;         // [rad/s]
  double accel_linear = 1.0;     // rate limit of vx, vy [m/s²]
  double accel_yaw = 2.0;        // rate limit of dyaw [rad/s²]
  double height_default = 0.74;  // [m] (the controller's standing height)
  double height_min = 0.30;      // [m]
  double height_max = 0.74;      // [m]
  double height_rate = 0.10;     // height change while a button is held [m/s]
  void validate() const;
};

/// Left stick: y forward → vx, x right → −vy (moves right). Right stick: x right → −dyaw (turns
/// right). Right controller buttons: upper (B) raises, lower (A) lowers the height.
class LocoMapping {
 public:
  explicit LocoMapping(const LocoMappingOptions& options = {});
  /// One step of `dt_s` seconds; returns the command (vx, vy, dyaw, height).
  g1::LocoCommand update(const xr::XrController& left, const xr::XrController& right, double dt_s);
  /// Zero velocities at once (dead-man released); the height is kept.
  void stop();
  const g1::LocoCommand& command() const { return u_; }

 private:
  LocoMappingOptions options_;
  g1::LocoCommand u_;
};

/// Dead zone with rescaling: 0 inside, then linear from 0 at the edge to ±1 at full deflection.
double apply_dead_zone(double value, double dead_zone);

}  // namespace omnidp::teleop
