#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "omnidp/robot/robot_state.hpp"

using namespace omnidp::robot;

TEST(RobotState, AssemblesBodyAndHandsInEpisodeOrder) {
  LowState low;
  for (int i = 0; i < kMotorSlots; ++i) low.motor_state[i].q = 0.01f * i;
  low.mode_machine = 5;
  low.imu_state.quaternion = {1, 0, 0, 0};
  HandState left, right;
  for (int i = 0; i < 7; ++i) {
    MotorState m;
    m.q = 1.0f + i;
    left.motor_state.push_back(m);
    m.q = -1.0f - i;
    right.motor_state.push_back(m);
  }
  RobotState s;
  apply_low_state(low, 100, s);
  apply_hand_state(left, Hand::kLeft, 101, s);
  apply_hand_state(right, Hand::kRight, 102, s);
  EXPECT_FLOAT_EQ(s.q[28], 0.28f);
  EXPECT_EQ(s.q[29], 1.0);
  EXPECT_EQ(s.q[35], 7.0);
  EXPECT_EQ(s.q[36], -1.0);
  EXPECT_EQ(s.q[42], -7.0);
  EXPECT_EQ(s.t_ns, 100);
  EXPECT_EQ(s.left_hand_t_ns, 101);
  EXPECT_EQ(s.right_hand_t_ns, 102);
  EXPECT_EQ(s.mode_machine, 5);
}

TEST(RobotState, ChecksRejectNonFiniteAndWrongCounts) {
  LowState low;
  EXPECT_FALSE(check_low_state(low));
  low.motor_state[7].dq = std::numeric_limits<float>::infinity();
  EXPECT_EQ(*check_low_state(low), "motor_state[7] has a non-finite value");
  low = {};
  low.motor_state[33].q = NAN;  // unused slot: ignored
  EXPECT_FALSE(check_low_state(low));
  low.imu_state.gyroscope[1] = NAN;
  EXPECT_TRUE(check_low_state(low));

  HandState hand;
  hand.motor_state.resize(6);
  EXPECT_EQ(*check_hand_state(hand), "motor_state has 6 motors, expected 7");
  hand.motor_state.resize(7);
  EXPECT_FALSE(check_hand_state(hand));

  LowCommand cmd;
  EXPECT_FALSE(check_low_command(cmd));
  cmd.motor_cmd[20].kp = -1;
  EXPECT_EQ(*check_low_command(cmd), "motor_cmd[20] has a negative gain");
  cmd.motor_cmd[20].kp = NAN;
  EXPECT_TRUE(check_low_command(cmd));

  HandCommand hc;
  EXPECT_TRUE(check_hand_command(hc));
  hc.motor_cmd.resize(7);
  EXPECT_FALSE(check_hand_command(hc));
}
