#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "omnidp/teleop/arm_mapping.hpp"
#include "omnidp/teleop/hand_mapping.hpp"
#include "omnidp/teleop/loco_mapping.hpp"

namespace omnidp::teleop {

void ArmMappingOptions::validate() const {
  if (!(scale > 0) || !std::isfinite(scale)) throw std::invalid_argument("scale must be > 0");
  if (!(release_grip < engage_grip))
    throw std::invalid_argument("release_grip must be below engage_grip");
}

ArmMapping::ArmMapping(const ArmMappingOptions& options) : options_(options) { options.validate(); }

void ArmMapping::calibrate(const Eigen::Isometry3d& torso_T_wrist_neutral) {
  target_ = torso_T_wrist_neutral;
  engaged_ = false;
}

const Eigen::Isometry3d& ArmMapping::update(const xr::XrController& c) {
  const bool tracked = c.head_T_controller.valid && c.head_T_controller.position.allFinite() &&
                       c.head_T_controller.orientation.coeffs().allFinite();
  const bool want = engaged_ ? c.grip > options_.release_grip : c.grip >= options_.engage_grip;
  if (!tracked || !want) {  // released or tracking lost: hold
    engaged_ = false;
    return target_;
  }
  const Eigen::Isometry3d ctrl = xr::to_robot_axes(c.head_T_controller.isometry());
  if (!engaged_) {  // engage: anchor both where they are now
    engaged_ = true;
    anchor_controller_ = ctrl;
    anchor_target_ = target_;
    return target_;
  }
  target_.translation() = anchor_target_.translation() +
                          options_.scale * (ctrl.translation() - anchor_controller_.translation());
  target_.linear() =
      ctrl.linear() * anchor_controller_.linear().transpose() * anchor_target_.linear();
  return target_;
}

HandMapping::HandMapping(const robot::RobotModel& model, robot::Hand hand) : hand_(hand) {
  const int first = hand == robot::Hand::kLeft ? 29 : 36;
  if (model.joints().size() < static_cast<size_t>(first + 7))
    throw std::invalid_argument("HandMapping: the model has no Dex3 hand joints");
  for (int i = 0; i < 7; ++i) {
    const auto& j = model.joints()[first + i];
    lower_[i] = j.lower;
    upper_[i] = j.upper;
    closed_[i] = std::abs(j.lower) > std::abs(j.upper) ? j.lower : j.upper;
  }
}

HandTargets HandMapping::map(const xr::XrController& c) const {
  const double close = std::clamp(std::isfinite(c.trigger) ? c.trigger : 0.0, 0.0, 1.0);
  HandTargets q{};
  // Slot 0: thumb opposition, half of its range toward the palm while the thumb is down.
  const double opposition = hand_ == robot::Hand::kLeft ? upper_[0] : lower_[0];
  q[0] = c.thumb ? 0.5 * opposition : 0.0;
  q[1] = 0.6 * close * closed_[1];
  q[2] = 0.8 * close * closed_[2];
  for (int i = 3; i < 7; ++i) q[i] = close * closed_[i];
  for (int i = 0; i < 7; ++i) q[i] = std::clamp(q[i], lower_[i], upper_[i]);
  return q;
}

double apply_dead_zone(double v, double dz) {
  if (!std::isfinite(v)) return 0.0;
  v = std::clamp(v, -1.0, 1.0);
  const double a = std::abs(v);
  if (a <= dz) return 0.0;
  return std::copysign((a - dz) / (1.0 - dz), v);
}

void LocoMappingOptions::validate() const {
  if (!(dead_zone >= 0 && dead_zone < 1))
    throw std::invalid_argument("dead_zone must be in [0, 1)");
  if (!(vx_forward_max >= 0 && vx_backward_max >= 0 && vy_max >= 0 && dyaw_max >= 0))
    throw std::invalid_argument("velocity caps must be >= 0");
  if (!(accel_linear > 0 && accel_yaw > 0 && height_rate >= 0))
    throw std::invalid_argument("rate limits must be > 0");
  if (!(height_min <= height_default && height_default <= height_max))
    throw std::invalid_argument("height_default must lie in [height_min, height_max]");
}

LocoMapping::LocoMapping(const LocoMappingOptions& options) : options_(options) {
  options.validate();
  u_ = {0, 0, 0, options.height_default};
}

g1::LocoCommand LocoMapping::update(const xr::XrController& left, const xr::XrController& right,
                                    double dt_s) {
  const auto& o = options_;
  if (!(dt_s > 0) || !std::isfinite(dt_s)) return u_;
  const double fwd = apply_dead_zone(left.stick.y(), o.dead_zone);
  const double side = apply_dead_zone(left.stick.x(), o.dead_zone);
  const double turn = apply_dead_zone(right.stick.x(), o.dead_zone);
  const double want_vx = fwd >= 0 ? fwd * o.vx_forward_max : fwd * o.vx_backward_max;
  const double want_vy = -side * o.vy_max;
  const double want_yaw = -turn * o.dyaw_max;
  auto approach = [](double cur, double want, double step) {
    return cur + std::clamp(want - cur, -step, step);
  };
  u_.vx = approach(u_.vx, want_vx, o.accel_linear * dt_s);
  u_.vy = approach(u_.vy, want_vy, o.accel_linear * dt_s);
  u_.dyaw = approach(u_.dyaw, want_yaw, o.accel_yaw * dt_s);
  const double dh = (right.button_upper ? 1.0 : 0.0) - (right.button_lower ? 1.0 : 0.0);
  u_.height = std::clamp(u_.height + dh * o.height_rate * dt_s, o.height_min, o.height_max);
  return u_;
}

void LocoMapping::stop() { u_.vx = u_.vy = u_.dyaw = 0.0; }

void TrackingGateOptions::validate() const {
  for (double v : {max_controller_from_head_m, max_head_from_origin_m, max_speed_m_s})
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument("tracking gate: bounds must be finite and > 0");
  if (!(jitter_m >= 0) || !std::isfinite(jitter_m))
    throw std::invalid_argument("tracking gate: jitter_m must be >= 0");
}

TrackingGate::TrackingGate(double max_distance_m, const TrackingGateOptions& options)
    : max_distance_m_(max_distance_m), options_(options) {
  options.validate();
  if (!(max_distance_m > 0))
    throw std::invalid_argument("tracking gate: max_distance_m must be > 0");
}

bool TrackingGate::plausible(const xr::XrPose& pose, int64_t t_ns) {
  if (!pose.valid) return false;
  const Eigen::Vector3d& p = pose.position;
  bool ok = p.allFinite() && pose.orientation.coeffs().allFinite() && p.norm() <= max_distance_m_;
  if (ok && has_last_) {
    const double dt_s = std::max(0.0, (t_ns - last_t_ns_) * 1e-9);
    ok = (p - last_position_).norm() <= options_.max_speed_m_s * dt_s + options_.jitter_m;
  }
  if (!ok) {
    ++rejected_;
    return false;
  }
  has_last_ = true;
  last_position_ = p;
  last_t_ns_ = t_ns;
  return true;
}

}  // namespace omnidp::teleop
