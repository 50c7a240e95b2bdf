#include "omnidp/teleop/teleop_controller.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "omnidp/clock.hpp"
#include "omnidp/robot/arm_kinematics.hpp"

namespace omnidp::teleop {

std::array<robot::ArmVector, 2> g1_ready_pose() {
  std::array<robot::ArmVector, 2> q;
  q[0] << -0.3, 0.15, 0.0, -0.5, 0.0, 0.8, 0.0;
  q[1] << -0.3, -0.15, 0.0, -0.5, 0.0, 0.8, 0.0;
  return q;
}

void TeleopOptions::validate() const {
  if (ready_pose)
    for (const auto& q : *ready_pose)
      if (!q.allFinite()) throw std::invalid_argument("teleop: ready_pose must be finite");
  arm.validate();
  ik.validate();
  loco.validate();
  filter.validate();
  tracking.validate();
  if (xr_timeout_ns <= 0) throw std::invalid_argument("teleop: xr_timeout_ns must be > 0");
  try {
    gains.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("teleop: ") + e.what());
  }
}

dataset::Pose7 to_pose7(const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.rotation());
  const Eigen::Vector3d p = pose.translation();
  return {p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()};
}

struct TeleopController::Impl {
  const robot::RobotModel* robot_model;
  TeleopOptions options;
  robot::KinematicsData kinematics;  // gravity feed-forward workspace
  std::array<robot::ArmChain, 2> chains;
  std::array<std::unique_ptr<ArmIk>, 2> ik;
  std::array<ArmMapping, 2> mapping;
  std::array<HandMapping, 2> hand;
  LocoMapping loco;
  robot::CommandFilter filter;
  // Per arm: the target last solved for and its result (reused while the target stands still).
  std::array<Eigen::Isometry3d, 2> solved_target;
  std::array<IkResult, 2> solved;
  std::array<HandTargets, 2> hand_q{};
  int64_t last_step_ns = 0;
  bool started = false;
  // Plausibility of the head and of each controller, judged once per XR frame.
  TrackingGate head_gate;
  std::array<TrackingGate, 2> hand_gate;
  int64_t gated_t_ns = INT64_MIN;
  std::array<bool, 2> implausible{};

  Impl(const robot::RobotModel& model, const TeleopOptions& o)
      : robot_model(&model),
        options(o),
        chains{robot::ArmChain::make(model, robot::Arm::kLeft),
               robot::ArmChain::make(model, robot::Arm::kRight)},
        mapping{ArmMapping(o.arm), ArmMapping(o.arm)},
        hand{HandMapping(model, robot::Hand::kLeft), HandMapping(model, robot::Hand::kRight)},
        loco(o.loco),
        filter(model, o.filter),
        head_gate(o.tracking.max_head_from_origin_m, o.tracking),
        hand_gate{TrackingGate(o.tracking.max_controller_from_head_m, o.tracking),
                  TrackingGate(o.tracking.max_controller_from_head_m, o.tracking)} {
    for (int a = 0; a < 2; ++a) {
      ArmIkOptions arm_ik = o.ik;
      if (o.ready_pose) {
        const robot::ArmVector& q = (*o.ready_pose)[a];
        for (int i = 0; i < 7; ++i)
          if (q[i] < chains[a].lower[i] || q[i] > chains[a].upper[i])
            throw std::invalid_argument(
                "teleop: ready_pose: " + model.joints()[chains[a].joints[i]].name + " " +
                std::to_string(q[i]) + " rad is outside its limits [" +
                std::to_string(chains[a].lower[i]) + ", " + std::to_string(chains[a].upper[i]) +
                "]");
        arm_ik.q_rest = q;
      }
      ik[a] = std::make_unique<ArmIk>(chains[a], arm_ik);
    }
  }
};

TeleopController::TeleopController(const robot::RobotModel& model, const TeleopOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(model, options);
}

TeleopController::~TeleopController() = default;

const TeleopOptions& TeleopController::options() const { return impl_->options; }
robot::FilterPhase TeleopController::phase() const { return impl_->filter.phase(); }
bool TeleopController::finished() const {
  return impl_->filter.phase() == robot::FilterPhase::kDone;
}

void TeleopController::start(const robot::RobotState& measured, int64_t steady_ns) {
  Impl& m = *impl_;
  for (int a = 0; a < 2; ++a) {
    robot::ArmVector q;
    if (m.options.ready_pose)
      q = (*m.options.ready_pose)[a];
    else
      for (int i = 0; i < 7; ++i) q[i] = measured.q[m.chains[a].joints[i]];
    m.ik[a]->reset(q);
    Eigen::Isometry3d wrist;
    robot::arm_forward(m.chains[a], m.ik[a]->last_good(), wrist);
    m.mapping[a] = ArmMapping(m.options.arm);
    m.mapping[a].calibrate(wrist);
    m.solved_target[a] = wrist;
    m.solved[a] = IkResult{};
    m.solved[a].q = m.ik[a]->last_good();
    m.solved[a].status = IkStatus::kConverged;
    m.solved[a].reached = true;
    // A hand not heard (NaN) starts from the open hand, the trigger released.
    bool heard = true;
    for (int i = 0; i < 7; ++i)
      heard = heard && std::isfinite(measured.q[g1::kFirstLeftHand + g1::kNumHandJoints * a + i]);
    m.hand_q[a] = m.hand[a].map(xr::XrController{});
    if (heard)
      for (int i = 0; i < 7; ++i)
        m.hand_q[a][i] = measured.q[g1::kFirstLeftHand + g1::kNumHandJoints * a + i];
  }
  m.loco = LocoMapping(m.options.loco);
  std::array<double, robot::kNumUpperBody> q_now{};
  for (int i = 0; i < robot::kNumUpperBody; ++i)
    q_now[i] = measured.q[robot::kFirstUpperBodyJoint + i];
  for (int a = 0; a < 2; ++a)
    for (int i = 0; i < 7; ++i)
      q_now[g1::kNumArmTargets + g1::kNumHandJoints * a + i] = m.hand_q[a][i];
  m.filter.start(q_now, steady_ns);
  m.last_step_ns = steady_ns;
  m.started = true;
}

void TeleopController::stop(int64_t steady_ns) {
  impl_->filter.stop(steady_ns);
  impl_->loco.stop();
}

TeleopStep TeleopController::step(const xr::XrFrame* xr, const robot::RobotState& measured,
                                  int64_t t_ns, int64_t steady_ns) {
  Impl& m = *impl_;
  if (!m.started) start(measured, steady_ns);
  TeleopStep out;
  const double dt_s = std::clamp((steady_ns - m.last_step_ns) * 1e-9, 0.0, 0.1);
  m.last_step_ns = steady_ns;
  const bool stopping = m.filter.phase() == robot::FilterPhase::kRampDown ||
                        m.filter.phase() == robot::FilterPhase::kDone;
  out.xr_fresh = xr != nullptr && t_ns - xr->t_ns <= m.options.xr_timeout_ns && !stopping;
  const xr::XrController* ctrl[2] = {nullptr, nullptr};
  std::array<xr::XrController, 2> gated;
  if (out.xr_fresh) {
    if (xr->t_ns != m.gated_t_ns) {  // a new frame: judge its poses once
      m.gated_t_ns = xr->t_ns;
      const bool head_ok =
          m.head_gate.plausible(xr->world_T_head, xr->t_ns) || !xr->world_T_head.valid;
      for (int a = 0; a < 2; ++a) {
        const xr::XrPose& p = (a == 0 ? xr->left : xr->right).head_T_controller;
        m.implausible[a] = p.valid && !(head_ok && m.hand_gate[a].plausible(p, xr->t_ns));
      }
    }
    for (int a = 0; a < 2; ++a) {
      gated[a] = a == 0 ? xr->left : xr->right;
      // An implausible pose is tracking lost: the clutch releases and the arm holds.
      if (m.implausible[a]) gated[a].head_T_controller.valid = false;
      ctrl[a] = &gated[a];
    }
    out.implausible = m.implausible;
  }

  const int64_t ik_begin = monotonic_ns();
  for (int a = 0; a < 2; ++a) {
    if (ctrl[a]) {
      m.mapping[a].update(*ctrl[a]);
      m.hand_q[a] = m.hand[a].map(*ctrl[a]);
    } else if (m.mapping[a].engaged()) {
      // Lost or stale tracking releases the clutch: the target stays where it is.
      xr::XrController released;
      m.mapping[a].update(released);
    }
    out.engaged[a] = m.mapping[a].engaged();
  }
  // An arm whose target stands still keeps its solution; both moving: one solve for the two.
  std::array<bool, 2> moved;
  for (int a = 0; a < 2; ++a) moved[a] = !m.mapping[a].target().isApprox(m.solved_target[a], 1e-12);
  if (moved[0] && moved[1])
    m.solved = solve_both(*m.ik[0], *m.ik[1], m.mapping[0].target(), m.mapping[1].target());
  for (int a = 0; a < 2; ++a) {
    if (moved[a] && !(moved[0] && moved[1])) m.solved[a] = m.ik[a]->solve(m.mapping[a].target());
    if (moved[a]) m.solved_target[a] = m.mapping[a].target();
    out.ik[a] = m.solved[a];
  }
  const int64_t ik_ns = monotonic_ns() - ik_begin;
  out.deadman = out.xr_fresh &&
                (xr->left.grip > m.options.arm.engage_grip ||
                 xr->right.grip > m.options.arm.engage_grip || out.engaged[0] || out.engaged[1]);

  robot::UpperBodyCommand desired;
  for (int a = 0; a < 2; ++a)
    for (int i = 0; i < 7; ++i) {
      desired.q[g1::kNumArmJoints * a + i] = m.solved[a].q[i];
      desired.q[g1::kNumArmTargets + g1::kNumHandJoints * a + i] = m.hand_q[a][i];
    }
  robot::set_gains(desired, m.options.gains);
  out.command = m.filter.apply(desired, steady_ns);
  out.phase = m.filter.phase();
  if (m.options.gravity_feedforward)  // the arms' weight at the targets sent
    robot::set_gravity_feedforward(out.command, *m.robot_model, measured.q, m.kinematics);

  robot::LocoCommand u;
  if (out.deadman) {
    u = m.loco.update(xr->left, xr->right, dt_s);
  } else {
    m.loco.stop();
    u = m.loco.command();
  }
  out.loco = u;

  dataset::TeleopSample& s = out.sample;
  s.t_ns = t_ns;
  if (xr != nullptr && xr->world_T_head.valid)
    s.head_pose = to_pose7(xr::to_robot_axes(xr->world_T_head.isometry()));
  s.left_wrist_target = to_pose7(m.mapping[0].target());
  s.right_wrist_target = to_pose7(m.mapping[1].target());
  for (int a = 0; a < 2; ++a)
    for (int i = 0; i < 7; ++i) s.ik_solution[g1::kNumArmJoints * a + i] = m.solved[a].q[i];
  s.ik_ok = m.solved[0].ok() && m.solved[1].ok();
  s.latency_ns[0] = xr != nullptr ? t_ns - xr->t_ns : 0;
  s.latency_ns[1] = ik_ns;
  return out;
}

EpisodeEvent EpisodeButtons::update(const xr::XrFrame& frame) {
  const bool x = frame.left.button_lower, y = frame.left.button_upper,
             click = frame.left.stick_click;
  EpisodeEvent e = EpisodeEvent::kNone;
  if (frame.t_ns - last_event_ns_ >= debounce_ns_) {
    if (x && !x_)
      e = EpisodeEvent::kStartOrSave;
    else if (y && !y_)
      e = EpisodeEvent::kSaveFailure;
    else if (click && !click_)
      e = EpisodeEvent::kDiscard;
  }
  if (e != EpisodeEvent::kNone) last_event_ns_ = frame.t_ns;
  x_ = x;
  y_ = y;
  click_ = click;
  return e;
}

}  // namespace omnidp::teleop
