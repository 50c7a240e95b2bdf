#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "omnidp/robot/command_filter.hpp"

using namespace omnidp::robot;

namespace {
constexpr int64_t kMs = 1'000'000;

std::array<double, kNumUpperBody> measured_pose() {
  // Mid-range minus 0.2 rad: desired_at(0.1) stays within every G1 range.
  const auto& joints = RobotModel::g1().joints();
  std::array<double, kNumUpperBody> q{};
  for (int i = 0; i < kNumUpperBody; ++i) {
    const auto& j = joints[kFirstUpperBodyJoint + i];
    q[i] = 0.5 * (j.lower + j.upper) - 0.2;
  }
  return q;
}

UpperBodyCommand desired_at(double offset) {
  UpperBodyCommand c;
  const auto q0 = measured_pose();
  for (int i = 0; i < kNumUpperBody; ++i) {
    c.q[i] = q0[i] + offset;
    c.kp[i] = 60;
    c.kd[i] = 2;
  }
  return c;
}
}  // namespace

TEST(CommandFilter, RampsWeightUpFromTheMeasuredPoseAndDownAfterStop) {
  CommandFilterOptions o;
  o.ramp_up_s = 0.5;
  o.ramp_down_s = 0.4;
  CommandFilter f(RobotModel::g1(), o);
  EXPECT_EQ(f.phase(), FilterPhase::kIdle);
  EXPECT_EQ(f.apply(desired_at(0.1), 0).arm_sdk_weight, 0.0);
  const auto q0 = measured_pose();
  f.start(q0, 0);
  // First step: the weight is 0 and the target is still the measured pose.
  UpperBodyCommand out = f.apply(desired_at(0.1), 0);
  EXPECT_EQ(out.arm_sdk_weight, 0.0);
  for (int i = 0; i < kNumUpperBody; ++i) EXPECT_DOUBLE_EQ(out.q[i], q0[i]);
  double last_weight = 0;
  int64_t t = 0;
  for (; t <= 500 * kMs; t += 5 * kMs) {
    out = f.apply(desired_at(0.1), t);
    EXPECT_GE(out.arm_sdk_weight, last_weight) << "t " << t;  // monotone, never a jump
    EXPECT_LE(out.arm_sdk_weight - last_weight, 5.0 / 500 + 1e-12);
    last_weight = out.arm_sdk_weight;
  }
  EXPECT_EQ(f.phase(), FilterPhase::kActive);
  for (; t <= 700 * kMs; t += 5 * kMs) out = f.apply(desired_at(0.1), t);
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(out.q[i], q0[i] + 0.1, 1e-9) << "joint " << 15 + i;
  EXPECT_EQ(out.kp[0], 60);
  f.stop(t);
  const auto held = out.q;
  for (int64_t end = t + 400 * kMs; t <= end + 10 * kMs; t += 5 * kMs) {
    out = f.apply(desired_at(0.3), t);  // the operator keeps moving: targets stay held
    EXPECT_LE(out.arm_sdk_weight, last_weight);
    EXPECT_GE(last_weight - out.arm_sdk_weight, 0.0);
    EXPECT_LE(last_weight - out.arm_sdk_weight, 5.0 / 400 + 1e-12);
    last_weight = out.arm_sdk_weight;
    EXPECT_EQ(out.q, held);
  }
  EXPECT_EQ(f.phase(), FilterPhase::kDone);
  EXPECT_EQ(out.arm_sdk_weight, 0.0);
}

TEST(CommandFilter, CapsVelocityAndClampsToJointLimits) {
  CommandFilterOptions o;
  o.ramp_up_s = 0;
  o.arm_velocity_max = 1.0;
  CommandFilter f(RobotModel::g1(), o);
  const auto q0 = measured_pose();
  f.start(q0, 0);
  // A 1 rad jump in one 10 ms step moves at most 1 rad/s * 10 ms.
  UpperBodyCommand out = f.apply(desired_at(1.0), 10 * kMs);
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(out.q[i] - q0[i], 0.01, 1e-12) << "joint " << 15 + i;
  EXPECT_GT(f.clamped(), 0u);
  // A long stall does not allow a big step: it counts as max_step_s.
  out = f.apply(desired_at(1.0), 2000 * kMs);
  EXPECT_NEAR(out.q[0] - q0[0], 0.01 + o.max_step_s * 1.0, 1e-12);
  // Far outside the range: converges to the limit, never beyond.
  for (int64_t t = 2000 * kMs; t < 12000 * kMs; t += 10 * kMs) out = f.apply(desired_at(50.0), t);
  for (int i = 0; i < kNumUpperBody; ++i) {
    EXPECT_LE(out.q[i], f.limits().upper[i] + 1e-12);
    EXPECT_NEAR(out.q[i], f.limits().upper[i], 1e-9) << "joint " << 15 + i;
  }
}

TEST(CommandFilter, NonFiniteDesiredValuesHoldAndBadGainsBecomeZero) {
  CommandFilterOptions o;
  o.ramp_up_s = 0;
  CommandFilter f(RobotModel::g1(), o);
  const auto q0 = measured_pose();
  f.start(q0, 0);
  UpperBodyCommand d = desired_at(0.0);
  d.q[3] = std::numeric_limits<double>::quiet_NaN();
  d.kp[4] = -5;
  d.kd[5] = std::numeric_limits<double>::infinity();
  const UpperBodyCommand out = f.apply(d, 10 * kMs);
  EXPECT_EQ(out.q[3], q0[3]);
  EXPECT_EQ(out.kp[4], 0.0);
  EXPECT_EQ(out.kd[5], 0.0);
  for (double v : out.q) EXPECT_TRUE(std::isfinite(v));
}

TEST(CommandFilter, RejectsBadOptions) {
  CommandFilterOptions o;
  o.arm_velocity_max = 0;
  EXPECT_THROW(CommandFilter(RobotModel::g1(), o), std::invalid_argument);
  o = {};
  o.ramp_down_s = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(CommandFilter, FreezeDuringTheRampUpHoldsTheWeightThenStopRampsDownFromIt) {
  CommandFilterOptions o;
  o.ramp_up_s = 1.0;
  o.ramp_down_s = 0.5;
  CommandFilter f(RobotModel::g1(), o);
  f.start(measured_pose(), 0);
  f.apply(desired_at(0.0), 300 * kMs);
  f.freeze(300 * kMs);
  EXPECT_EQ(f.phase(), FilterPhase::kActive);
  const double w = f.weight();
  EXPECT_NEAR(w, 0.3, 1e-9);
  EXPECT_NEAR(f.apply(desired_at(0.0), 800 * kMs).arm_sdk_weight, w, 1e-12);  // no further rise
  f.stop(800 * kMs);
  EXPECT_NEAR(f.apply(desired_at(0.0), 1050 * kMs).arm_sdk_weight, w * 0.5, 1e-9);
  EXPECT_EQ(f.apply(desired_at(0.0), 1400 * kMs).arm_sdk_weight, 0.0);
}
