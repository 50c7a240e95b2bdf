#pragma once
// The last stage before the wire (pure, no I/O): keeps upper-body targets within the joint
// limits and a velocity cap, ramps in from the measured pose, and ramps the rt/arm_sdk blend
// weight up on start and down on stop so the arms are never dropped at once.

#include <array>
#include <cstdint>

#include "omnidp/robot/robot_link.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::robot {

struct CommandFilterOptions {
  double ramp_up_s = 1.0;          // blend weight 0 -> 1 and pose blend after start [s]
  double ramp_down_s = 1.0;        // blend weight 1 -> 0 after stop [s]
  double arm_velocity_max = 2.0;   // cap on arm target speed [rad/s] (URDF limit if lower)
  double hand_velocity_max = 8.0;  // cap on hand target speed [rad/s] (URDF limit if lower)
  double max_step_s = 0.05;        // a longer gap between steps counts as this long [s]
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

enum class FilterPhase {
  kIdle,      // not started: nothing should be sent
  kRampUp,    // weight rising, targets blending from the measured pose to the desired ones
  kActive,    // full weight, targets as desired (clamped)
  kRampDown,  // weight falling, targets held
  kDone,      // weight reached 0 after stop: safe to stop sending
};
const char* to_string(FilterPhase phase);

/// Joint ranges and speeds of joints 15..42, episode order, from the model.
struct UpperBodyLimits {
  std::array<double, kNumUpperBody> lower{}, upper{}, velocity{};
  static UpperBodyLimits from(const RobotModel& model, const CommandFilterOptions& options);
};

class CommandFilter {
 public:
  explicit CommandFilter(const RobotModel& model, const CommandFilterOptions& options = {});

  /// Begins the ramp-up from the measured upper-body positions (joints 15..42) at t_ns.
  void start(const std::array<double, kNumUpperBody>& q_measured, int64_t t_ns);
  /// Begins the ramp-down at t_ns; targets are held where they are.
  void stop(int64_t t_ns);
  /// Ends a ramp-up at the weight reached (kActive at that weight): it rises no further.
  void freeze(int64_t t_ns);
  /// The command to send at t_ns for the desired one: q clamped to the limits, its change since
  /// the last output capped by the velocity limits, blended from the start pose while ramping up,
  /// held while ramping down; arm_sdk_weight set by the phase. Non-finite desired values hold the
  /// previous output. Gains, dq and tau pass through (non-finite or negative gains become 0).
  UpperBodyCommand apply(const UpperBodyCommand& desired, int64_t t_ns);

  FilterPhase phase() const { return phase_; }
  double weight() const { return weight_; }
  const UpperBodyLimits& limits() const { return limits_; }
  /// How many joint values were clamped (limit or velocity) since start.
  uint64_t clamped() const { return clamped_; }

 private:
  void advance_phase(int64_t t_ns);

  CommandFilterOptions options_;
  UpperBodyLimits limits_;
  FilterPhase phase_ = FilterPhase::kIdle;
  int64_t phase_start_ns_ = 0, last_ns_ = 0;
  double weight_ = 0, weight_at_stop_ = 0;
  double frozen_weight_ = 1.0;  // kActive's weight (below 1 only after freeze())
  std::array<double, kNumUpperBody> q_start_{}, q_out_{};
  UpperBodyCommand last_{};
  uint64_t clamped_ = 0;
};

}  // namespace omnidp::robot
