#include "omnidp/robot/command_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace omnidp::robot {

void CommandFilterOptions::validate() const {
  auto positive = [](double v, const char* name, bool allow_zero) {
    if (!std::isfinite(v) || v < 0 || (!allow_zero && v == 0))
      throw std::invalid_argument(std::string("command filter: ") + name + " must be " +
                                  (allow_zero ? ">= 0" : "> 0") + ", got " + std::to_string(v));
  };
  positive(ramp_up_s, "ramp_up_s", true);
  positive(ramp_down_s, "ramp_down_s", true);
  positive(arm_velocity_max, "arm_velocity_max", false);
  positive(hand_velocity_max, "hand_velocity_max", false);
  positive(max_step_s, "max_step_s", false);
}

const char* to_string(FilterPhase phase) {
  switch (phase) {
    case FilterPhase::kIdle:
      return "idle";
    case FilterPhase::kRampUp:
      return "ramp-up";
    case FilterPhase::kActive:
      return "active";
    case FilterPhase::kRampDown:
      return "ramp-down";
    case FilterPhase::kDone:
      return "done";
  }
  return "?";
}

UpperBodyLimits UpperBodyLimits::from(const RobotModel& model,
                                      const CommandFilterOptions& options) {
  const auto& joints = model.joints();
  if (joints.size() != kNumJoints)
    throw std::invalid_argument("command filter: model has " + std::to_string(joints.size()) +
                                " joints, expected " + std::to_string(kNumJoints));
  UpperBodyLimits l;
  for (int i = 0; i < kNumUpperBody; ++i) {
    const JointInfo& j = joints[kFirstUpperBodyJoint + i];
    l.lower[i] = j.lower;
    l.upper[i] = j.upper;
    const double cap =
        i < g1::kNumArmTargets ? options.arm_velocity_max : options.hand_velocity_max;
    l.velocity[i] = j.velocity > 0 ? std::min(cap, j.velocity) : cap;
  }
  return l;
}

CommandFilter::CommandFilter(const RobotModel& model, const CommandFilterOptions& options)
    : options_(options) {
  options_.validate();
  limits_ = UpperBodyLimits::from(model, options_);
}

void CommandFilter::start(const std::array<double, kNumUpperBody>& q_measured, int64_t t_ns) {
  for (int i = 0; i < kNumUpperBody; ++i) {
    const double q =
        std::isfinite(q_measured[i]) ? q_measured[i] : 0.5 * (limits_.lower[i] + limits_.upper[i]);
    q_start_[i] = std::clamp(q, limits_.lower[i], limits_.upper[i]);
  }
  q_out_ = q_start_;
  last_ = {};
  last_.q = q_out_;
  phase_ = FilterPhase::kRampUp;
  phase_start_ns_ = last_ns_ = t_ns;
  weight_ = 0;
  frozen_weight_ = 1.0;
  clamped_ = 0;
  if (options_.ramp_up_s == 0) {
    phase_ = FilterPhase::kActive;
    weight_ = 1;
  }
}

void CommandFilter::stop(int64_t t_ns) {
  if (phase_ == FilterPhase::kIdle || phase_ == FilterPhase::kDone ||
      phase_ == FilterPhase::kRampDown)
    return;
  phase_ = FilterPhase::kRampDown;
  phase_start_ns_ = t_ns;
  weight_at_stop_ = weight_;
  if (options_.ramp_down_s == 0) {
    phase_ = FilterPhase::kDone;
    weight_ = 0;
  }
}

void CommandFilter::freeze(int64_t t_ns) {
  if (phase_ != FilterPhase::kRampUp) return;
  advance_phase(t_ns);
  frozen_weight_ = weight_;
  phase_ = FilterPhase::kActive;
}

void CommandFilter::advance_phase(int64_t t_ns) {
  const double since_s = std::max<int64_t>(0, t_ns - phase_start_ns_) * 1e-9;
  if (phase_ == FilterPhase::kRampUp) {
    weight_ = std::min(1.0, since_s / options_.ramp_up_s);
    if (weight_ >= 1.0) phase_ = FilterPhase::kActive;
  } else if (phase_ == FilterPhase::kActive) {
    weight_ = frozen_weight_;
  } else if (phase_ == FilterPhase::kRampDown) {
    weight_ = weight_at_stop_ * std::max(0.0, 1.0 - since_s / options_.ramp_down_s);
    if (weight_ <= 0.0) {
      weight_ = 0;
      phase_ = FilterPhase::kDone;
    }
  }
}

UpperBodyCommand CommandFilter::apply(const UpperBodyCommand& desired, int64_t t_ns) {
  if (phase_ == FilterPhase::kIdle) {
    UpperBodyCommand idle = last_;
    idle.arm_sdk_weight = 0;
    return idle;
  }
  const double dt = std::clamp((t_ns - last_ns_) * 1e-9, 0.0, options_.max_step_s);
  last_ns_ = std::max(last_ns_, t_ns);
  const bool ramping_up = phase_ == FilterPhase::kRampUp;
  advance_phase(t_ns);
  const bool holding = phase_ == FilterPhase::kRampDown || phase_ == FilterPhase::kDone;
  // Smoothstep of the ramp-up progress: the targets leave the measured pose gently.
  const double s = ramping_up ? weight_ * weight_ * (3 - 2 * weight_) : 1.0;

  UpperBodyCommand out;
  for (int i = 0; i < kNumUpperBody; ++i) {
    double goal = q_out_[i];
    if (!holding && std::isfinite(desired.q[i])) {
      goal = std::clamp(desired.q[i], limits_.lower[i], limits_.upper[i]);
      if (std::abs(goal - desired.q[i]) > 1e-6) ++clamped_;  // not float32 rounding at a limit
      goal = q_start_[i] + s * (goal - q_start_[i]);
    }
    const double max_step = limits_.velocity[i] * dt;
    const double step = std::clamp(goal - q_out_[i], -max_step, max_step);
    if (step != goal - q_out_[i]) ++clamped_;
    q_out_[i] += step;
    out.q[i] = q_out_[i];
    auto finite_or = [](double v, double fallback) { return std::isfinite(v) ? v : fallback; };
    out.dq[i] = holding ? 0.0 : finite_or(desired.dq[i], 0.0);
    out.tau[i] = finite_or(desired.tau[i], 0.0);
    out.kp[i] = std::max(0.0, finite_or(desired.kp[i], 0.0));
    out.kd[i] = std::max(0.0, finite_or(desired.kd[i], 0.0));
  }
  out.arm_sdk_weight = weight_;
  last_ = out;
  return out;
}

}  // namespace omnidp::robot
