#include "omnidp/robot/robot_link.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

#include "omnidp/clock.hpp"
#include "omnidp/robot/loco_api.hpp"
#include "omnidp/robot/loco_client.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/robot/tick_clock.hpp"

namespace omnidp::robot {
namespace {
constexpr int kFirstArmJoint = 15;
constexpr int kFirstArmSdkSlot = 12;    // waist yaw: rt/arm_sdk covers the waist and both arms
constexpr uint8_t kDex3Enabled = 0x01;  // status bits 4..6 of the Dex3 motor mode byte

uint8_t dex3_mode(int motor) { return static_cast<uint8_t>((motor & 0x0F) | (kDex3Enabled << 4)); }
}  // namespace

namespace {
// The body's joint angles for a gravity torque: measured, the arms at the command's targets
// (a NaN counts as 0).
std::array<double, kNumJoints> pose_for_gravity(const UpperBodyCommand& command,
                                                const std::array<double, kNumJoints>& measured_q) {
  std::array<double, kNumJoints> q{};
  for (size_t j = 0; j < q.size(); ++j)
    if (std::isfinite(measured_q[j])) q[j] = measured_q[j];
  for (int i = 0; i < kNumArmTargets; ++i)
    if (std::isfinite(command.q[i]))
      q[static_cast<size_t>(kFirstUpperBodyJoint + i)] = command.q[i];
  return q;
}
}  // namespace

struct RobotLink::Impl {
  RobotLinkOptions options;
  std::unique_ptr<DdsWire> wire;
  mutable std::mutex mutex;
  mutable std::condition_variable state_arrived;  // at every rt/lowstate
  // Hand states may come before the first rt/lowstate: they are kept here, but state() stays
  // nullopt (and no command copies a mode_machine of 0) until the body is heard.
  RobotState state;
  TickClock tick_clock;
  std::optional<std::array<double, 3>> waist_hold;  // rt/arm_sdk waist targets (first send)
  KinematicsData kinematics;                        // the waist feed-forward's workspace
  bool body_heard = false;
  std::function<void(const RobotState&)> state_cb;
  std::function<void(const ObservedCommand&)> command_cb;
  ObservedCommand observed;
  bool observed_hands[2] = {false, false};
  int64_t last_arm_command_ns = 0;
  // Hand and loco messages update the command in force; they add a row of their own only while
  // no arm command has come for this long (a program driving only the hands or the legs). With
  // an arm stream, one row per arm message: senders publish hands and loco first.
  static constexpr int64_t kArmQuietNs = 50'000'000;
  // Observed SetVelocity: in force until its duration has passed.
  int64_t observed_velocity_until_ns = 0;

  // Locomotion service output (loco_output kUnitree), used by the sending thread only.
  std::unique_ptr<LocoClient> loco_client;
  struct LocoStream {
    bool any_sent = false;
    std::array<double, 3> last_v{};
    int64_t last_v_ns = 0;
    int zero_repeats = 0;  // zero velocities sent since the last non-zero one
    double last_height = std::nan("");
    int64_t last_height_ns = 0;
    // A command without a height came before any with one: the heights that follow are
    // commands (a replay's or a policy's), the first of them sent too.
    bool height_unset_seen = false;
    // The last SetStandHeight's request id until its answer; a height sent only once (unlike
    // the velocity, kept alive) is sent again when its request got no answer or was not written.
    int64_t height_request_id = 0;
    bool height_resend = false;
    std::vector<LocoReply> awaiting_fsm;  // refused walking commands, told once GetFsmId answers
    int64_t fsm_query_id = 0;
    std::map<std::pair<int64_t, int32_t>, std::pair<int64_t, uint64_t>>
        said;  // last said, unsaid count
    std::vector<std::string> problems;
  } loco;

  void loco_problem(const LocoReply& r, std::optional<int> fsm, int64_t now) {
    auto& [last, unsaid] = loco.said[{r.api_id, r.code}];
    if (last != 0 && now - last < 5'000'000'000) {
      ++unsaid;
      return;
    }
    std::string line =
        loco::describe_failure(r.api_id, r.code, fsm, loco_client->options().service);
    if (unsaid) line += " (" + std::to_string(unsaid) + " more since)";
    last = now;
    unsaid = 0;
    loco.problems.push_back(std::move(line));
  }

  void poll_loco(int64_t now) {
    for (const LocoReply& r : loco_client->poll(now)) {
      if (r.id != 0 && r.id == loco.height_request_id) {
        loco.height_request_id = 0;
        if (r.code == loco::kErrClientTimeout || r.code == loco::kErrClientSend)
          loco.height_resend = true;  // lost on the way (a refusal is said below, not resent)
      }
      if (r.id == loco.fsm_query_id) {
        loco.fsm_query_id = 0;
        std::optional<int> fsm;
        if (r.ok())
          if (auto v = loco::parse_data_number(r.data)) fsm = static_cast<int>(*v);
        for (const LocoReply& w : loco.awaiting_fsm) loco_problem(w, fsm, now);
        loco.awaiting_fsm.clear();
        continue;
      }
      if (r.ok()) continue;
      // A refused walking command: ask the FSM id (without waiting) to say why.
      if (r.code != loco::kErrClientTimeout &&
          (r.api_id == loco::kSetVelocity || r.api_id == loco::kSetStandHeight)) {
        loco.awaiting_fsm.push_back(r);
        if (!loco.fsm_query_id) loco.fsm_query_id = loco_client->send(loco::kGetFsmId, "");
        if (loco.fsm_query_id) continue;
        for (const LocoReply& w : loco.awaiting_fsm) loco_problem(w, std::nullopt, now);
        loco.awaiting_fsm.clear();
        continue;
      }
      loco_problem(r, std::nullopt, now);
    }
  }

  bool send_loco_service(const LocoCommand& c) {
    const int64_t now = host_time_ns();
    poll_loco(now);
    const std::array<double, 3> v{c.vx, c.vy, c.dyaw};
    const bool zero = v == std::array<double, 3>{0, 0, 0};
    const bool was_zero = loco.last_v == std::array<double, 3>{0, 0, 0};
    const int64_t since = now - loco.last_v_ns;
    const auto keepalive = static_cast<int64_t>(options.loco_keepalive_s * 1e9);
    bool due;
    if (!loco.any_sent)
      due = true;
    else if (zero)
      due = !was_zero ||
            (loco.zero_repeats < 2 && since >= keepalive);  // stop at once, then twice more
    else
      due = (v != loco.last_v && since >= 20'000'000) || since >= keepalive;
    bool ok = true;
    if (due) {
      ok = loco_client->send(loco::kSetVelocity,
                             loco::velocity_parameter({v, options.loco_velocity_duration_s})) != 0;
      loco.any_sent = true;
      loco.zero_repeats = zero ? (was_zero ? loco.zero_repeats + 1 : 0) : 0;
      loco.last_v = v;
      loco.last_v_ns = now;
    }
    if (std::isnan(c.height)) {
      // not commanded: the robot keeps its height
      if (std::isnan(loco.last_height)) loco.height_unset_seen = true;
    } else if (std::isnan(loco.last_height) && !loco.height_unset_seen) {
      // The first height of a stream that began with one (the teleop's loco map starts at
      // its default) is the robot's own: not sent.
      loco.last_height = c.height;
    } else if (std::isnan(loco.last_height) || loco.height_resend ||
               (std::abs(c.height - loco.last_height) > 0.005 &&
                now - loco.last_height_ns >= 200'000'000)) {
      const int64_t id = loco_client->send(loco::kSetStandHeight, loco::data_parameter(c.height));
      ok = id != 0 && ok;
      loco.height_request_id = id;
      loco.height_resend = id == 0;  // not written: again with the next command
      loco.last_height = c.height;
      loco.last_height_ns = now;
    }
    return ok;
  }

  void emit_if_arm_quiet(int64_t t) {
    bool quiet;
    {
      std::lock_guard lock(mutex);
      quiet = t - last_arm_command_ns > kArmQuietNs;
    }
    if (quiet) emit_command(t);
  }

  const char* arm_topic() const {
    return options.arm_topic == ArmTopic::kArmSdk ? topic::kArmSdk : topic::kLowCmd;
  }

  void emit_command(int64_t t) {
    std::function<void(const ObservedCommand&)> cb;
    ObservedCommand c;
    {
      std::lock_guard lock(mutex);
      observed.t_ns = t;
      // A SetVelocity's duration has passed: the robot stands.
      if (observed_velocity_until_ns != 0 && t > observed_velocity_until_ns) {
        observed.loco.vx = observed.loco.vy = observed.loco.dyaw = 0;
        observed_velocity_until_ns = 0;
      }
      // Hands never commanded yet hold their measured position.
      for (int h = 0; h < 2; ++h)
        if (!observed_hands[h])
          for (int i = 0; i < kHandJoints; ++i)
            observed.q_target[kNumArmTargets + h * kHandJoints + i] =
                state.q[kFirstLeftHand + h * kHandJoints + i];
      c = observed;
      observed.set_mask = {};  // the next row says what was set after this one
      cb = command_cb;
    }
    if (cb) cb(c);
  }
};

RobotLink::RobotLink(const RobotLinkOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.wire = std::make_unique<DdsWire>(options.dds);
  m.wire->on_low_state(topic::kLowState, [this](const LowState& low, int64_t t) {
    Impl& self = *impl_;
    std::function<void(const RobotState&)> cb;
    RobotState s;
    {
      std::lock_guard lock(self.mutex);
      apply_low_state(low, t, self.state);
      self.state.t_ns = self.tick_clock.stamp(low.tick, t);  // when the robot sent it
      self.body_heard = true;
      s = self.state;
      cb = self.state_cb;
    }
    self.state_arrived.notify_all();
    mark_unheard_hands(s, self.options.stale_after_ns);
    if (cb) cb(s);
  });
  auto hand = [this](Hand side) {
    return [this, side](const HandState& h, int64_t t) {
      std::lock_guard lock(impl_->mutex);
      apply_hand_state(h, side, t, impl_->state);
    };
  };
  m.wire->on_hand_state(topic::kLeftHandState, hand(Hand::kLeft));
  m.wire->on_hand_state(topic::kRightHandState, hand(Hand::kRight));
  if (options.observe_commands) {
    for (const char* t : {topic::kArmSdk, topic::kLowCmd}) {
      const bool arm_sdk = std::string(t) == topic::kArmSdk;
      m.wire->on_low_command(t, [this, arm_sdk](const LowCommand& c, int64_t t_ns) {
        {
          std::lock_guard lock(impl_->mutex);
          for (int i = 0; i < kNumArmTargets; ++i)
            impl_->observed.q_target[i] = c.motor_cmd[kFirstArmJoint + i].q;
          // The G1 applies rt/arm_sdk's waist and arm slots whatever their mode, rt/lowcmd's
          // slots with mode 1.
          for (int j = 0; j < kBodyJoints; ++j)
            if (arm_sdk ? j >= kFirstArmSdkSlot : c.motor_cmd[j].mode == 1) {
              impl_->observed.q_target_all[j] = c.motor_cmd[j].q;
              impl_->observed.set_mask[j] = 1;
            }
          // rt/lowcmd has the motors outright; rt/arm_sdk only as much as its weight (as sent).
          impl_->observed.arm_weight = arm_sdk ? c.motor_cmd[kArmSdkWeightSlot].q : 1.0;
          impl_->last_arm_command_ns = t_ns;
        }
        impl_->emit_command(t_ns);
      });
    }
    for (int h = 0; h < 2; ++h) {
      m.wire->on_hand_command(
          h == 0 ? topic::kLeftHandCmd : topic::kRightHandCmd,
          [this, h](const HandCommand& c, int64_t t_ns) {
            {
              std::lock_guard lock(impl_->mutex);
              for (int i = 0; i < kHandJoints; ++i) {
                impl_->observed.q_target[kNumArmTargets + h * kHandJoints + i] = c.motor_cmd[i].q;
                impl_->observed.q_target_all[kFirstLeftHand + h * kHandJoints + i] =
                    c.motor_cmd[i].q;
                impl_->observed.set_mask[kFirstLeftHand + h * kHandJoints + i] = 1;
              }
              impl_->observed_hands[h] = true;
            }
            impl_->emit_if_arm_quiet(t_ns);
          });
    }
    m.wire->on_loco_command(topic::kLocoCmd, [this](const LocoCommandMessage& c, int64_t t_ns) {
      {
        std::lock_guard lock(impl_->mutex);
        impl_->observed.loco = {c.vx, c.vy, c.dyaw, c.height};
        impl_->observed_velocity_until_ns = 0;
      }
      impl_->emit_if_arm_quiet(t_ns);
    });
    // Whoever drives the G1's locomotion service (our teleop, Unitree's loco client example):
    // SetVelocity and SetStandHeight requests as sent.
    m.wire->on_api_request(topic::kSportRequest, [this](const ApiRequest& r, int64_t t_ns) {
      {
        std::lock_guard lock(impl_->mutex);
        if (r.api_id == loco::kSetVelocity) {
          const auto p = loco::parse_velocity_parameter(r.parameter);
          if (!p) return;
          impl_->observed.loco.vx = p->velocity[0], impl_->observed.loco.vy = p->velocity[1],
          impl_->observed.loco.dyaw = p->velocity[2];
          impl_->observed_velocity_until_ns = loco::velocity_end_ns(*p, t_ns);
        } else if (r.api_id == loco::kSetStandHeight) {
          const auto h = loco::parse_data_number(r.parameter);
          if (!h) return;
          impl_->observed.loco.height = *h;
        } else {
          return;
        }
      }
      impl_->emit_if_arm_quiet(t_ns);
    });
  }
  if (options.loco_output == LocoOutput::kUnitree) {
    LocoClientOptions lo;
    lo.timeout_ns = static_cast<int64_t>(options.loco_timeout_s * 1e9);
    m.loco_client = std::make_unique<LocoClient>(*m.wire, lo);
  }
}

// The DDS readers go first: their callbacks use the state and lock below them.
RobotLink::~RobotLink() {
  impl_->loco_client.reset();
  impl_->wire.reset();
}

std::optional<RobotState> RobotLink::state() const {
  RobotState s;
  {
    std::lock_guard lock(impl_->mutex);
    if (!impl_->body_heard) return std::nullopt;
    s = impl_->state;
  }
  mark_unheard_hands(s, impl_->options.stale_after_ns);
  return s;
}

void RobotLink::on_state(std::function<void(const RobotState&)> callback) {
  std::lock_guard lock(impl_->mutex);
  impl_->state_cb = std::move(callback);
}

void RobotLink::on_command(std::function<void(const ObservedCommand&)> callback) {
  std::lock_guard lock(impl_->mutex);
  impl_->command_cb = std::move(callback);
}

Staleness RobotLink::staleness(int64_t now_ns) const {
  std::lock_guard lock(impl_->mutex);
  Staleness s;
  if (!impl_->body_heard) return s;
  const int64_t limit = impl_->options.stale_after_ns;
  auto stale = [&](int64_t t) { return t == 0 || now_ns - t > limit; };
  s.body = stale(impl_->state.receive_t_ns);
  s.left_hand = stale(impl_->state.left_hand_t_ns);
  s.right_hand = stale(impl_->state.right_hand_t_ns);
  return s;
}

bool RobotLink::send(const UpperBodyCommand& c) {
  Impl& m = *impl_;
  if (!(c.arm_sdk_weight >= 0.0 && c.arm_sdk_weight <= 1.0)) return false;
  // Any bad value rejects the whole command: no half-sent targets.
  for (int i = 0; i < kNumUpperBody; ++i)
    if (!std::isfinite(c.q[i]) || !std::isfinite(c.dq[i]) || !std::isfinite(c.tau[i]) ||
        !std::isfinite(c.kp[i]) || !std::isfinite(c.kd[i]) || c.kp[i] < 0 || c.kd[i] < 0)
      return false;
  LowCommand low;
  {
    std::lock_guard lock(m.mutex);
    if (m.body_heard) {
      low.mode_machine = m.state.mode_machine;
      low.mode_pr = m.state.mode_pr;
    }
    if (!m.waist_hold) {
      m.waist_hold.emplace();
      for (int j = 0; j < 3; ++j) {
        const double q = m.body_heard ? m.state.q[kFirstArmSdkSlot + j] : 0.0;
        (*m.waist_hold)[j] = std::isfinite(q) ? q : 0.0;
      }
    }
    if (m.options.arm_topic == ArmTopic::kArmSdk) {
      std::array<double, 3> waist_tau{};
      if (m.options.waist_gravity_feedforward && m.body_heard) {
        // The upper body's weight at the measured pose, the arms at their targets.
        const auto& model = RobotModel::g1();
        std::array<double, kNumJoints> tau;
        gravity_torques(model, pose_for_gravity(c, m.state.q), m.kinematics, tau);
        for (int j = 0; j < 3; ++j) waist_tau[j] = tau[static_cast<size_t>(kFirstArmSdkSlot + j)];
      }
      for (int j = 0; j < 3; ++j) {
        MotorCommand& mc = low.motor_cmd[kFirstArmSdkSlot + j];
        mc.mode = 1;
        mc.q = static_cast<float>((*m.waist_hold)[j]);
        mc.tau = static_cast<float>(waist_tau[j]);
        mc.kp = static_cast<float>(m.options.waist_kp);
        mc.kd = static_cast<float>(m.options.waist_kd);
      }
    }
  }
  for (int i = 0; i < kNumArmTargets; ++i) {
    MotorCommand& mc = low.motor_cmd[kFirstArmJoint + i];
    mc.mode = 1;
    mc.q = static_cast<float>(c.q[i]);
    mc.dq = static_cast<float>(c.dq[i]);
    mc.tau = static_cast<float>(c.tau[i]);
    mc.kp = static_cast<float>(c.kp[i]);
    mc.kd = static_cast<float>(c.kd[i]);
  }
  if (m.options.arm_topic == ArmTopic::kArmSdk)
    low.motor_cmd[kArmSdkWeightSlot].q = static_cast<float>(c.arm_sdk_weight);
  HandCommand hands[2];
  for (int h = 0; h < 2; ++h) {
    hands[h].motor_cmd.resize(kHandJoints);
    for (int i = 0; i < kHandJoints; ++i) {
      const int k = kNumArmTargets + h * kHandJoints + i;
      MotorCommand& mc = hands[h].motor_cmd[i];
      mc.mode = dex3_mode(i);
      mc.q = static_cast<float>(c.q[k]);
      mc.dq = static_cast<float>(c.dq[k]);
      mc.tau = static_cast<float>(c.tau[k]);
      mc.kp = static_cast<float>(c.kp[k]);
      mc.kd = static_cast<float>(c.kd[k]);
    }
  }
  // Hands first: a recorder's row for the arm message then carries these hand targets.
  const bool left = m.wire->publish(topic::kLeftHandCmd, hands[0]);
  const bool right = m.wire->publish(topic::kRightHandCmd, hands[1]);
  const bool arm = m.wire->publish(m.arm_topic(), low);
  return arm && left && right;
}

void RobotLink::advertise_commands() {
  Impl& m = *impl_;
  m.wire->advertise_hand_command(topic::kLeftHandCmd);
  m.wire->advertise_hand_command(topic::kRightHandCmd);
  m.wire->advertise_low_command(m.arm_topic());
  if (!m.loco_client) m.wire->advertise_loco_command(topic::kLocoCmd);
}

std::vector<std::string> RobotLink::command_topics() const {
  const Impl& m = *impl_;
  return {m.arm_topic(), topic::kLeftHandCmd, topic::kRightHandCmd,
          m.loco_client ? loco::request_topic(m.loco_client->options().service) : topic::kLocoCmd};
}

bool RobotLink::send(const LocoCommand& c) {
  if (!std::isfinite(c.vx) || !std::isfinite(c.vy) || !std::isfinite(c.dyaw)) return false;
  if (impl_->loco_client) {
    if (std::isinf(c.height)) return false;
    return impl_->send_loco_service(c);  // a NaN height leaves the robot's height alone
  }
  LocoCommandMessage msg{host_time_ns(), c.vx, c.vy, c.dyaw, c.height};
  return impl_->wire->publish(topic::kLocoCmd, msg);
}

std::vector<std::string> RobotLink::take_loco_problems() {
  Impl& m = *impl_;
  if (!m.loco_client) return {};
  m.poll_loco(host_time_ns());
  std::vector<std::string> out;
  out.swap(m.loco.problems);
  return out;
}

std::optional<std::string> RobotLink::check_loco_service() {
  Impl& m = *impl_;
  if (!m.loco_client) return std::nullopt;
  const auto timeout = static_cast<int64_t>(m.options.loco_timeout_s * 1e9);
  const LocoReply r = m.loco_client->wait_for_service(timeout);
  if (r.code == loco::kErrClientTimeout)
    return "the locomotion service does not answer (nothing on " +
           std::string(topic::kSportResponse) + " within " +
           std::to_string(static_cast<int>(std::lround(m.options.loco_timeout_s * 1000))) +
           " ms): walking commands go nowhere. Is the robot's loco service up? (`omnidp sim` "
           "serves it; "
           "--loco-output topic sends rt/omnidp/loco_cmd instead)";
  if (!r.ok()) return loco::describe_failure(r.api_id, r.code);
  const auto fsm = loco::parse_data_number(r.data);
  if (!fsm) return "GetFsmId (7001): the answer has no number in \"data\": '" + r.data + "'";
  const int id = static_cast<int>(*fsm);
  if (loco::is_walking_fsm(id)) return std::nullopt;
  return "the robot is " + loco::not_walking_text(id) +
         ": use the remote to enter it, or walking commands are refused";
}

const char* RobotLink::arm_topic_name() const { return impl_->arm_topic(); }
OtherCommandWriters RobotLink::other_command_writers() const {
  return {impl_->wire->stats(topic::kArmSdk).other_writers,
          impl_->wire->stats(topic::kLowCmd).other_writers};
}

std::string OtherCommandWriters::describe() const {
  std::string s;
  if (arm_sdk) s += std::to_string(arm_sdk) + " on rt/arm_sdk";
  if (lowcmd) s += (s.empty() ? "" : ", ") + std::to_string(lowcmd) + " on rt/lowcmd";
  return s.empty() ? "none" : s;
}

TopicStats RobotLink::stats(const std::string& topic) const { return impl_->wire->stats(topic); }
void RobotLink::on_point_cloud(const std::string& topic,
                               std::function<void(const PointCloud2&, int64_t)> callback) {
  impl_->wire->on_point_cloud(topic, std::move(callback));
}

void set_gravity_feedforward(UpperBodyCommand& command, const RobotModel& model,
                             const std::array<double, kNumJoints>& measured_q,
                             KinematicsData& data) {
  std::array<double, kNumJoints> tau;
  gravity_torques(model, pose_for_gravity(command, measured_q), data, tau);
  for (int i = 0; i < kNumArmTargets; ++i)
    command.tau[i] = tau[static_cast<size_t>(kFirstUpperBodyJoint + i)];
}

void UpperBodyGains::validate() const {
  for (double g : {arm_kp, arm_kd, hand_kp, hand_kd})
    if (!std::isfinite(g) || g < 0)
      throw std::invalid_argument("PD gains must be finite and >= 0 (arm kp " +
                                  std::to_string(arm_kp) + ", kd " + std::to_string(arm_kd) +
                                  "; hand kp " + std::to_string(hand_kp) + ", kd " +
                                  std::to_string(hand_kd) + ")");
}

void set_gains(UpperBodyCommand& command, const UpperBodyGains& gains) {
  for (int i = 0; i < kNumUpperBody; ++i) {
    command.kp[i] = i < kNumArmTargets ? gains.arm_kp : gains.hand_kp;
    command.kd[i] = i < kNumArmTargets ? gains.arm_kd : gains.hand_kd;
  }
}

std::optional<RobotState> RobotLink::wait_for_state(double timeout_s, int64_t max_age_ns,
                                                    const std::atomic<bool>& stop) const {
  const Impl& m = *impl_;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(timeout_s));
  std::unique_lock lock(m.mutex);
  for (;;) {
    if (m.body_heard && host_time_ns() - m.state.t_ns <= max_age_ns) {
      RobotState s = m.state;
      lock.unlock();
      mark_unheard_hands(s, m.options.stale_after_ns);
      return s;
    }
    if (stop) return std::nullopt;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      char within[32];
      std::snprintf(within, sizeof within, "%.1f", timeout_s);
      throw std::runtime_error(
          std::string(m.body_heard ? "no fresh robot state" : "no robot state") +
          " (rt/lowstate) on DDS domain " + std::to_string(m.options.dds.domain_id) + " within " +
          within + " s: is the robot or `omnidp sim` running? (try omnidp doctor)");
    }
    // `stop` is set by another thread without a notification: look at it every 10 ms.
    m.state_arrived.wait_until(lock, std::min(deadline, now + std::chrono::milliseconds(10)));
  }
}

std::optional<OtherCommandWriters> OtherWriterWatch::poll(const RobotLink& link, int64_t mono_ns) {
  if (mono_ns < next_ns_) return std::nullopt;
  next_ns_ = mono_ns + interval_ns_;
  return link.other_command_writers();
}

}  // namespace omnidp::robot
