// Interop with a real second DDS implementation: the CycloneDDS peer (cyclone_peer.c, types
// from the same IDL through idlc) plays the robot; we are the Fast DDS side.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "interop_pattern.h"
#include "omnidp/robot/crc.hpp"
#include "omnidp/robot/dds_wire.hpp"
#include "robot_test_util.hpp"

using namespace omnidp::robot;
using namespace omnidp::test;

namespace {

MotorState motor_state(uint32_t seq, uint32_t base) {
  MotorState m;
  m.mode = pattern_u8(seq, base);
  m.q = pattern_f(seq, base + 1);
  m.dq = pattern_f(seq, base + 2);
  m.ddq = pattern_f(seq, base + 3);
  m.tau_est = pattern_f(seq, base + 4);
  m.temperature = {pattern_i16(seq, base + 5), pattern_i16(seq, base + 6)};
  m.vol = pattern_f(seq, base + 7);
  m.sensor = {pattern_u(seq, base + 8), pattern_u(seq, base + 9)};
  m.motorstate = pattern_u(seq, base + 10);
  for (uint32_t r = 0; r < 4; ++r) m.reserve[r] = pattern_u(seq, base + 11 + r);
  return m;
}

ImuState imu(uint32_t seq, uint32_t base) {
  ImuState s;
  for (uint32_t i = 0; i < 4; ++i) s.quaternion[i] = pattern_f(seq, base + i);
  for (uint32_t i = 0; i < 3; ++i) {
    s.gyroscope[i] = pattern_f(seq, base + 4 + i);
    s.accelerometer[i] = pattern_f(seq, base + 7 + i);
    s.rpy[i] = pattern_f(seq, base + 10 + i);
  }
  s.temperature = pattern_i16(seq, base + 13);
  return s;
}

// What the peer sends as state `seq` (mirrors cyclone_peer.c), CRC from our implementation.
LowState expected_low_state(uint32_t seq) {
  LowState s;
  s.version = {pattern_u(seq, 0), pattern_u(seq, 1)};
  s.mode_pr = pattern_u8(seq, 2);
  s.mode_machine = 5;
  s.tick = seq;
  s.imu_state = imu(seq, 10);
  for (uint32_t i = 0; i < 35; ++i) s.motor_state[i] = motor_state(seq, 100 + i * 20);
  for (uint32_t i = 0; i < 40; ++i) s.wireless_remote[i] = pattern_u8(seq, 900 + i);
  for (uint32_t i = 0; i < 4; ++i) s.reserve[i] = pattern_u(seq, 950 + i);
  s.crc = compute_crc(s);
  return s;
}

HandState expected_hand_state(uint32_t seq, int h) {
  HandState s;
  for (uint32_t i = 0; i < 7; ++i)
    s.motor_state.push_back(motor_state(seq, 2000 + h * 200 + i * 20));
  s.imu_state = imu(seq, 2500 + h * 20);
  s.power_v = pattern_f(seq, 2600 + h);
  s.power_a = pattern_f(seq, 2610 + h);
  s.system_v = pattern_f(seq, 2620 + h);
  s.device_v = pattern_f(seq, 2630 + h);
  s.error = {pattern_u(seq, 2640 + h), pattern_u(seq, 2650 + h)};
  s.reserve = {seq, 0};
  return s;
}

LowCommand command(uint32_t seq) {
  LowCommand c;
  c.mode_pr = 0;
  c.mode_machine = 5;
  for (uint32_t i = 0; i < 35; ++i) {
    MotorCommand& m = c.motor_cmd[i];
    m.mode = pattern_u8(seq, 3000 + i);
    m.q = pattern_f(seq, 3100 + i);
    m.dq = pattern_f(seq, 3200 + i);
    m.tau = pattern_f(seq, 3300 + i);
    m.kp = std::abs(pattern_f(seq, 3400 + i));
    m.kd = std::abs(pattern_f(seq, 3500 + i));
    m.reserve = pattern_u(seq, 3600 + i);
  }
  c.reserve = {seq, pattern_u(seq, 3701), pattern_u(seq, 3702), pattern_u(seq, 3703)};
  c.crc = compute_crc(c);
  return c;
}

HandCommand hand_command(uint32_t seq, int h) {
  HandCommand c;
  for (uint32_t i = 0; i < 7; ++i) {
    MotorCommand m;
    m.mode = static_cast<uint8_t>(i | 0x10);
    m.q = pattern_f(seq, 4000 + h * 100 + i);
    m.kp = 1.5f;
    m.kd = 0.1f;
    m.reserve = seq;
    c.motor_cmd.push_back(m);
  }
  c.reserve = {seq, 1, 2, 3};
  return c;
}

}  // namespace

TEST(CycloneInterop, ExchangesStatesAndCommandsBothWaysWithMatchingCrc) {
  const int domain = dds_domain();
  const auto env = cyclone_environment();
  DdsWire wire(loopback_options(domain));

  std::mutex mu;
  uint64_t states_ok = 0, states_bad = 0, hands_ok = 0, hands_bad = 0;
  std::string first_mismatch;
  std::map<uint32_t, LowCommand> sent;
  std::map<uint32_t, HandCommand> sent_hands[2];
  uint64_t echoes_ok = 0, echoes_bad = 0, hand_echoes_ok = 0, hand_echoes_bad = 0;

  wire.on_low_state(topic::kLowState, [&](const LowState& s, int64_t) {
    const LowState want = expected_low_state(s.tick);
    std::lock_guard lock(mu);
    if (s == want) {
      ++states_ok;
    } else {
      ++states_bad;
      if (first_mismatch.empty()) first_mismatch = "lowstate tick " + std::to_string(s.tick);
    }
  });
  for (int h = 0; h < 2; ++h)
    wire.on_hand_state(h ? topic::kRightHandState : topic::kLeftHandState,
                       [&, h](const HandState& s, int64_t) {
                         std::lock_guard lock(mu);
                         if (s == expected_hand_state(s.reserve[0], h)) {
                           ++hands_ok;
                         } else {
                           ++hands_bad;
                           if (first_mismatch.empty()) first_mismatch = "hand " + std::to_string(h);
                         }
                       });
  wire.on_low_command("rt/echo/arm_sdk", [&](const LowCommand& c, int64_t) {
    std::lock_guard lock(mu);
    auto it = sent.find(c.reserve[0]);
    (it != sent.end() && it->second == c ? echoes_ok : echoes_bad)++;
  });
  for (int h = 0; h < 2; ++h)
    wire.on_hand_command(
        h ? "rt/echo/dex3/right/cmd" : "rt/echo/dex3/left/cmd",
        [&, h](const HandCommand& c, int64_t) {
          std::lock_guard lock(mu);
          auto it = sent_hands[h].find(c.reserve[0]);
          (it != sent_hands[h].end() && it->second == c ? hand_echoes_ok : hand_echoes_bad)++;
        });

  ChildProcess peer({OMNIDP_CYCLONE_PEER, std::to_string(domain), "4"}, env);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // discovery settles
  for (uint32_t seq = 1; seq <= 400; ++seq) {
    const LowCommand c = command(seq);
    {
      std::lock_guard lock(mu);
      sent[seq] = c;
      sent_hands[0][seq] = hand_command(seq, 0);
      sent_hands[1][seq] = hand_command(seq, 1);
    }
    ASSERT_TRUE(wire.publish(topic::kArmSdk, c));
    ASSERT_TRUE(wire.publish(topic::kLeftHandCmd, sent_hands[0][seq]));
    ASSERT_TRUE(wire.publish(topic::kRightHandCmd, sent_hands[1][seq]));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string report = peer.wait_output();
  SCOPED_TRACE("peer: " + report);
  const auto j = nlohmann::json::parse(report);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  std::lock_guard lock(mu);
  EXPECT_EQ(j["lowstate_bytes"], kLowStateBytes);
  EXPECT_EQ(j["lowcmd_bytes"], kLowCommandBytes);
  // Cyclone -> Fast DDS: every state field equal, wrong CRCs and NaNs dropped and counted.
  EXPECT_GT(states_ok, 1000u);
  EXPECT_EQ(states_bad, 0u) << first_mismatch;
  const auto st = wire.stats(topic::kLowState);
  EXPECT_GT(st.dropped_crc, 10u);
  EXPECT_LE(st.dropped_crc, j["bad_crc_sent"].get<uint64_t>());
  EXPECT_GT(st.dropped_invalid, 10u);
  EXPECT_GT(hands_ok, 300u);
  EXPECT_EQ(hands_bad, 0u) << first_mismatch;
  EXPECT_GT(wire.stats(topic::kLeftHandState).dropped_invalid, 0u);  // the 6-motor states
  // Fast DDS -> Cyclone: the peer's own CRC agrees with ours on every command.
  EXPECT_GT(j["lowcmd_received"].get<int>(), 300);
  EXPECT_EQ(j["lowcmd_crc_ok"], j["lowcmd_received"]);
  EXPECT_EQ(j["handcmd_7_motors"], j["handcmd_received"]);
  // And back: every echo equals what we sent, field by field, CRC included.
  EXPECT_GT(echoes_ok, 300u);
  EXPECT_EQ(echoes_bad, 0u);
  EXPECT_GT(hand_echoes_ok, 600u);
  EXPECT_EQ(hand_echoes_bad, 0u);
}
