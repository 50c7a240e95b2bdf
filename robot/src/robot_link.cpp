#include "omnidp/robot/robot_link.hpp"

#include <cmath>
#include <mutex>
#include <string>

namespace omnidp::robot {
namespace {
constexpr int kFirstArmJoint = 15;
constexpr uint8_t kDex3Enabled = 0x01;  // status bits 4..6 of the Dex3 motor mode byte

uint8_t dex3_mode(int motor) { return static_cast<uint8_t>((motor & 0x0F) | (kDex3Enabled << 4)); }
}  // namespace

struct RobotLink::Impl {
  RobotLinkOptions options;
  std::unique_ptr<DdsWire> wire;
  mutable std::mutex mutex;
  // Hand states may come before the first rt/lowstate: they are kept here, but state() stays
  // nullopt (and no command copies a mode_machine of 0) until the body is heard.
  RobotState state;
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
      // Hands never commanded yet hold their measured position.
      for (int h = 0; h < 2; ++h)
        if (!observed_hands[h])
          for (int i = 0; i < kHandJoints; ++i)
            observed.q_target[14 + h * 7 + i] = state.q[kFirstLeftHand + h * 7 + i];
      c = observed;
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
      self.body_heard = true;
      s = self.state;
      cb = self.state_cb;
    }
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
          for (int i = 0; i < 14; ++i) impl_->observed.q_target[i] = c.motor_cmd[kFirstArmJoint + i].q;
          // rt/lowcmd has the motors outright; rt/arm_sdk only as much as its weight (as sent).
          impl_->observed.arm_weight = arm_sdk ? c.motor_cmd[kArmSdkWeightSlot].q : 1.0;
          impl_->last_arm_command_ns = t_ns;
        }
        impl_->emit_command(t_ns);
      });
    }
    for (int h = 0; h < 2; ++h) {
      m.wire->on_hand_command(h == 0 ? topic::kLeftHandCmd : topic::kRightHandCmd,
                              [this, h](const HandCommand& c, int64_t t_ns) {
                                {
                                  std::lock_guard lock(impl_->mutex);
                                  for (int i = 0; i < kHandJoints; ++i)
                                    impl_->observed.q_target[14 + h * 7 + i] = c.motor_cmd[i].q;
                                  impl_->observed_hands[h] = true;
                                }
                                impl_->emit_if_arm_quiet(t_ns);
                              });
    }
    m.wire->on_loco_command(topic::kLocoCmd, [this](const LocoCommandMessage& c, int64_t t_ns) {
      {
        std::lock_guard lock(impl_->mutex);
        impl_->observed.loco = {c.vx, c.vy, c.dyaw, c.height};
      }
      impl_->emit_if_arm_quiet(t_ns);
    });
  }
}

// The DDS readers go first: their callbacks use the state and lock below them.
RobotLink::~RobotLink() { impl_->wire.reset(); }

std::optional<RobotState> RobotLink::state() const {
  std::lock_guard lock(impl_->mutex);
  if (!impl_->body_heard) return std::nullopt;
  return impl_->state;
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
  s.body = stale(impl_->state.t_ns);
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
  }
  for (int i = 0; i < 14; ++i) {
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
      const int k = 14 + h * 7 + i;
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

bool RobotLink::send(const LocoCommand& c) {
  LocoCommandMessage msg{realtime_ns(), c.vx, c.vy, c.dyaw, c.height};
  return impl_->wire->publish(topic::kLocoCmd, msg);
}

const char* RobotLink::arm_topic_name() const { return impl_->arm_topic(); }
OtherCommandWriters RobotLink::other_command_writers() const {
  return {impl_->wire->stats(topic::kArmSdk).other_writers, impl_->wire->stats(topic::kLowCmd).other_writers};
}

std::string OtherCommandWriters::describe() const {
  std::string s;
  if (arm_sdk) s += std::to_string(arm_sdk) + " on rt/arm_sdk";
  if (lowcmd) s += (s.empty() ? "" : ", ") + std::to_string(lowcmd) + " on rt/lowcmd";
  return s.empty() ? "none" : s;
}

TopicStats RobotLink::stats(const std::string& topic) const { return impl_->wire->stats(topic); }
DdsWire& RobotLink::wire() { return *impl_->wire; }

}  // namespace omnidp::robot
