// The control step with real Ipopt solves: take-over, clutch, dead-man, stale XR.
#include <gtest/gtest.h>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/teleop/teleop_controller.hpp"

using namespace omnidp;
using namespace omnidp::teleop;

namespace {
constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 1'700'000'000'000'000'000;

robot::RobotState measured_state() {
  robot::RobotState s;  // every joint heard: zero but for the elbows
  s.t_ns = s.receive_t_ns = s.left_hand_t_ns = s.right_hand_t_ns = kT0;
  s.q.fill(0);
  s.dq.fill(0);
  s.tau.fill(0);
  s.q[18] = 1.2;  // left elbow bent
  s.q[25] = 1.2;  // right elbow bent
  return s;
}

// Both controllers 30 cm in front of and 20 cm (less up_m) below the head, left/right of it; OpenXR
// axes.
xr::XrFrame xr_frame(int64_t t_ns, double grip, double up_m = 0, double stick_y = 0) {
  xr::XrFrame f;
  f.t_ns = t_ns;
  f.world_T_head.valid = true;
  f.world_T_head.position = {0, 1.6, 0};
  for (int a = 0; a < 2; ++a) {
    xr::XrController& c = a == 0 ? f.left : f.right;
    c.head_T_controller.valid = true;
    c.head_T_controller.position = {a == 0 ? -0.2 : 0.2, -0.2 + up_m, -0.3};
    c.grip = grip;
  }
  f.left.stick = {0, stick_y};
  return f;
}

Eigen::Vector3d left_wrist(const robot::UpperBodyCommand& c) {
  static const auto chain = robot::ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  robot::ArmVector q;
  for (int i = 0; i < 7; ++i) q[i] = c.q[i];
  Eigen::Isometry3d T;
  robot::arm_forward(chain, q, T);
  return T.translation();
}
#ifdef OMNIDP_SANITIZED
constexpr double kIkSlowdown =
    20;  // a sanitizer build solves ~20x slower: the time cap grows alike
#else
constexpr double kIkSlowdown = 1;
#endif

}  // namespace

TEST(TeleopController, TakesOverFromTheMeasuredPoseThenFollowsTheEngagedController) {
  TeleopOptions o;
  o.ready_pose.reset();  // the arms stay where they are measured
  o.ik.max_cpu_time_s *= kIkSlowdown;
  o.filter.ramp_up_s = 0.2;
  // Tracking weights (the default regularisation makes the wrist trail by design).
  o.ik.w_regularization = 1e-6;
  o.ik.w_smoothness = 0;
  TeleopController tc(robot::RobotModel::g1(), o);
  const auto s = measured_state();
  tc.start(s, kT0);
  TeleopStep st = tc.step(nullptr, s, kT0);
  EXPECT_EQ(st.command.arm_sdk_weight, 0.0);
  for (int i = 0; i < 28; ++i)
    EXPECT_NEAR(st.command.q[i], s.q[15 + i], 1e-9) << "joint " << 15 + i;
  const Eigen::Vector3d neutral = left_wrist(st.command);

  int64_t t = kT0;
  // Engage the grips without moving: the arms stay where they are through the ramp.
  for (int k = 1; k <= 30; ++k) {
    t = kT0 + k * 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 1.0);
    st = tc.step(&f, s, t);
  }
  EXPECT_EQ(st.phase, robot::FilterPhase::kActive);
  EXPECT_EQ(st.command.arm_sdk_weight, 1.0);
  EXPECT_TRUE(st.engaged[0] && st.engaged[1] && st.deadman);
  EXPECT_LT((left_wrist(st.command) - neutral).norm(), 2e-3);

  // Raise both controllers 6 cm (OpenXR +y): the left wrist rises 6 cm (robot +z).
  for (int k = 1; k <= 100; ++k) {
    t += 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 1.0, 0.06 * std::min(1.0, k / 50.0));
    st = tc.step(&f, s, t);
  }
  const Eigen::Vector3d moved = left_wrist(st.command) - neutral;
  EXPECT_NEAR(moved.x(), 0.0, 0.002);
  EXPECT_NEAR(moved.y(), 0.0, 0.002);
  EXPECT_NEAR(moved.z(), 0.06, 0.002);
  EXPECT_TRUE(st.sample.ik_ok);
  EXPECT_EQ(st.sample.t_ns, t);
  EXPECT_NEAR(st.sample.left_wrist_target[2] - neutral.z(), 0.06, 1e-9);
  EXPECT_GT(st.sample.latency_ns[1], 0);

  // Release the grips and move on: the arm holds.
  const auto held = st.command.q;
  for (int k = 1; k <= 20; ++k) {
    t += 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 0.0, 0.3);
    st = tc.step(&f, s, t);
  }
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(st.command.q[i], held[i], 1e-6);

  // Stop: the weight ramps down to 0 and the targets stay.
  tc.stop(t);
  for (int k = 1; k <= 120 && !tc.finished(); ++k) {
    t += 10 * kMs;
    st = tc.step(nullptr, s, t);
    EXPECT_GE(st.command.arm_sdk_weight, 0.0);
  }
  EXPECT_TRUE(tc.finished());
  EXPECT_EQ(st.command.arm_sdk_weight, 0.0);
  for (int i = 0; i < 14; ++i) EXPECT_NEAR(st.command.q[i], held[i], 1e-6);
}

// The default options: the arms ramp from the measured pose (elbows straightened) to the ready
// pose, then the engaged right hand reaches down, forward and across like the bundled trace,
// its orientation kept, and the IK reaches (default weights) at nearly every step.
TEST(TeleopController, RampsToTheReadyPoseThenReachesDownForwardAndAcross) {
  TeleopOptions o;
  o.ik.max_cpu_time_s *= kIkSlowdown;
  ASSERT_TRUE(o.ready_pose.has_value());
  const auto ready = *o.ready_pose;
  TeleopController tc(robot::RobotModel::g1(), o);
  const auto s = measured_state();
  tc.start(s, kT0);
  int64_t t = kT0;
  TeleopStep st;
  for (int k = 1; k <= 150; ++k) {  // 1.5 s, nobody engaged: the ramp, then the ready pose
    t += 10 * kMs;
    st = tc.step(nullptr, s, t);
  }
  EXPECT_EQ(st.command.arm_sdk_weight, 1.0);
  for (int a = 0; a < 2; ++a)
    for (int i = 0; i < 7; ++i)
      EXPECT_NEAR(st.command.q[7 * a + i], ready[a][i], 1e-9) << "arm " << a << " joint " << i;
  const auto chain = robot::ArmChain::make(robot::RobotModel::g1(), robot::Arm::kRight);
  Eigen::Isometry3d ready_wrist;
  robot::arm_forward(chain, ready[1], ready_wrist);
  EXPECT_TRUE(st.sample.right_wrist_target[0] == ready_wrist.translation().x() &&
              st.sample.right_wrist_target[2] == ready_wrist.translation().z())
      << "the neutral target is the ready pose's wrist";

  // Down 8 cm and forward 3 cm, then 15 cm to the left (OpenXR: -y, -z, then -x), at 72 Hz.
  int steps = 0, reached = 0;
  const auto move = [&](const Eigen::Vector3d& from, const Eigen::Vector3d& to, double seconds) {
    const int n = static_cast<int>(seconds * 72);
    for (int k = 1; k <= n; ++k) {
      t += 13'889'000;
      xr::XrFrame f = xr_frame(t, 1.0);
      const double u = static_cast<double>(k) / n;
      f.right.head_T_controller.position += from + u * (to - from);
      st = tc.step(&f, s, t);
      ++steps;
      reached += st.sample.ik_ok;
    }
  };
  const Eigen::Vector3d down(0, -0.08, -0.03), across(-0.15, -0.08, -0.03);
  move({0, 0, 0}, {0, 0, 0}, 0.3);  // engage
  move({0, 0, 0}, down, 1.5);
  move(down, across, 1.5);
  EXPECT_GE(reached, steps * 95 / 100) << "of " << steps << " steps";
  robot::ArmVector q;
  for (int i = 0; i < 7; ++i) q[i] = st.ik[1].q[i];
  Eigen::Isometry3d wrist;
  robot::arm_forward(chain, q, wrist);
  const Eigen::Vector3d moved = wrist.translation() - ready_wrist.translation();
  EXPECT_NEAR(moved.x(), 0.03, 2e-3);  // robot axes: forward, left, up
  EXPECT_NEAR(moved.y(), 0.15, 2e-3);
  EXPECT_NEAR(moved.z(), -0.08, 2e-3);
  EXPECT_LT(Eigen::AngleAxisd(wrist.rotation().transpose() * ready_wrist.rotation()).angle(),
            0.0175);
}

TEST(TeleopController, WalksOnlyWithTheDeadManHeldAndFreshXr) {
  TeleopOptions o;
  o.ik.max_cpu_time_s *= kIkSlowdown;
  o.filter.ramp_up_s = 0;
  TeleopController tc(robot::RobotModel::g1(), o);
  const auto s = measured_state();
  tc.start(s, kT0);
  int64_t t = kT0;
  TeleopStep st;
  for (int k = 0; k < 100; ++k) {  // stick forward, grips open: no motion
    t += 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 0.0, 0, 1.0);
    st = tc.step(&f, s, t);
  }
  EXPECT_FALSE(st.deadman);
  EXPECT_EQ(st.loco.vx, 0.0);
  for (int k = 0; k < 100; ++k) {  // grip held: accelerates to the cap
    t += 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 1.0, 0, 1.0);
    st = tc.step(&f, s, t);
  }
  EXPECT_NEAR(st.loco.vx, o.loco.vx_forward_max, 1e-9);
  EXPECT_NEAR(st.loco.height, o.loco.height_default, 1e-9);
  // The XR stream stops: after the timeout the command stops at once.
  const xr::XrFrame last = xr_frame(t, 1.0, 0, 1.0);
  t += o.xr_timeout_ns + 10 * kMs;
  st = tc.step(&last, s, t);
  EXPECT_FALSE(st.xr_fresh);
  EXPECT_EQ(st.loco.vx, 0.0);
  EXPECT_GT(st.sample.latency_ns[0], o.xr_timeout_ns);
}

TEST(EpisodeButtons, PressEdgesAreEventsDebounced) {
  EpisodeButtons b(300 * kMs);
  xr::XrFrame f;
  f.t_ns = kT0;
  EXPECT_EQ(b.update(f), EpisodeEvent::kNone);
  f.left.button_lower = true;
  f.t_ns += 10 * kMs;
  EXPECT_EQ(b.update(f), EpisodeEvent::kStartOrSave);
  f.t_ns += 10 * kMs;
  EXPECT_EQ(b.update(f), EpisodeEvent::kNone);  // still held
  f.left.button_lower = false;
  f.t_ns += 10 * kMs;
  b.update(f);
  f.left.button_lower = true;  // a bounce within 300 ms
  f.t_ns += 10 * kMs;
  EXPECT_EQ(b.update(f), EpisodeEvent::kNone);
  f.left.button_lower = false;
  f.left.button_upper = true;
  f.t_ns += 400 * kMs;
  EXPECT_EQ(b.update(f), EpisodeEvent::kSaveFailure);
  f.left.button_upper = false;
  f.left.stick_click = true;
  f.t_ns += 400 * kMs;
  EXPECT_EQ(b.update(f), EpisodeEvent::kDiscard);
}

// A controller reported 1e6 m away for 1 s, or jumping faster than a hand moves, is tracking lost:
// the engaged arm holds instead of being dragged to its reach limit, and resumes without a jump.
TEST(TeleopController, ImplausiblePosesHoldTheArm) {
  TeleopOptions o;
  o.ready_pose.reset();  // held from the first step (no ramp to the ready pose)
  o.ik.max_cpu_time_s *= kIkSlowdown;
  o.filter.ramp_up_s = 0.1;
  TeleopController tc(robot::RobotModel::g1(), o);
  const auto s = measured_state();
  tc.start(s, kT0);
  int64_t t = kT0;
  TeleopStep st;
  for (int k = 1; k <= 30; ++k) {  // engage, ramp in
    t += 10 * kMs;
    const xr::XrFrame f = xr_frame(t, 1.0);
    st = tc.step(&f, s, t);
  }
  ASSERT_TRUE(st.engaged[1]);
  EXPECT_FALSE(st.implausible[1]);
  const auto held = st.command.q;
  auto max_move = [&](const robot::UpperBodyCommand& c) {
    double m = 0;
    for (int i = 0; i < 14; ++i) m = std::max(m, std::abs(c.q[i] - held[i]));
    return m;
  };

  // 1 s at 1e6 m (in the head frame: the WebXR world position minus the head's).
  for (int k = 1; k <= 100; ++k) {
    t += 10 * kMs;
    xr::XrFrame f = xr_frame(t, 1.0);
    f.right.head_T_controller.position = {1e6, 1e6, 1e6};
    st = tc.step(&f, s, t);
    EXPECT_TRUE(st.implausible[1]) << "step " << k;
    EXPECT_FALSE(st.engaged[1]);
    EXPECT_FALSE(st.implausible[0]);
  }
  EXPECT_LT(max_move(st.command), 1e-6) << "the arm moved on a pose 1e6 m away";

  // Within reach but 0.5 m in 10 ms (50 m/s): a jump, not a hand.
  t += 10 * kMs;
  xr::XrFrame jump = xr_frame(t, 1.0);
  st = tc.step(&jump, s, t);  // back where it was: plausible, re-anchors
  EXPECT_FALSE(st.implausible[1]);
  for (int k = 1; k <= 30; ++k) {
    t += 10 * kMs;
    jump = xr_frame(t, 1.0);
    jump.right.head_T_controller.position.x() += 0.5;
    st = tc.step(&jump, s, t);
    // Rejected until 10 m/s could have covered it; then the clutch re-anchors there.
    EXPECT_EQ(st.implausible[1], k < 5) << "step " << k;
    EXPECT_LT(max_move(st.command), 1e-6) << "the arm followed a 50 m/s jump (step " << k << ")";
  }

  // The arm follows a real motion again.
  for (int k = 1; k <= 60; ++k) {
    t += 10 * kMs;
    xr::XrFrame f = xr_frame(t, 1.0, 0.05 * std::min(1.0, k / 30.0));
    f.right.head_T_controller.position.x() += 0.5;
    st = tc.step(&f, s, t);
    EXPECT_FALSE(st.implausible[1]);
  }
  EXPECT_TRUE(st.engaged[1]);
  EXPECT_GT(max_move(st.command), 0.01) << "the arm no longer follows";
}

TEST(TrackingGate, BoundsAndSpeed) {
  TrackingGate g(1.5);
  xr::XrPose p;
  p.valid = true;
  p.position = {0.2, -0.2, -0.3};
  EXPECT_TRUE(g.plausible(p, 0));
  p.position.x() += 0.04;  // within the jitter at the same instant
  EXPECT_TRUE(g.plausible(p, 0));
  p.position.x() += 0.5;  // 0.5 m in 10 ms
  EXPECT_FALSE(g.plausible(p, 10 * kMs));
  EXPECT_TRUE(g.plausible(p, 100 * kMs));  // 0.5 m in 100 ms: 5 m/s
  p.position = {2.0, 0, 0};                // beyond the bound, however slowly
  EXPECT_FALSE(g.plausible(p, 10'000 * kMs));
  p.position = {std::nan(""), 0, 0};
  EXPECT_FALSE(g.plausible(p, 20'000 * kMs));
  p.valid = false;
  EXPECT_FALSE(g.plausible(p, 30'000 * kMs));
  EXPECT_EQ(g.rejected(), 3u);  // the invalid pose is not a rejection: it is untracked
}
