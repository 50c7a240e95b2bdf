#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "omnidp/robot/crc.hpp"

using namespace omnidp::robot;

namespace {
// unitree_sdk2's crc32_core as its description reads, bit by bit (the table form must agree).
uint32_t crc_bitwise(const std::vector<uint32_t>& words, size_t len) {
  uint32_t crc = 0xFFFFFFFF;
  const uint32_t poly = 0x04C11DB7;
  for (size_t i = 0; i < len; ++i) {
    uint32_t bit = 1u << 31;
    for (int b = 0; b < 32; ++b) {
      crc = (crc & 0x80000000u) ? (crc << 1) ^ poly : crc << 1;
      if (words[i] & bit) crc ^= poly;
      bit >>= 1;
    }
  }
  return crc;
}
}  // namespace

TEST(Crc, LayoutMatchesTheSdkStructSizes) {
  EXPECT_EQ(struct_words(LowCommand{}).size() * 4, kLowCommandBytes);
  EXPECT_EQ(struct_words(LowState{}).size() * 4, kLowStateBytes);
}

TEST(Crc, MatchesPublishedTestVectors) {
  EXPECT_EQ(compute_crc(LowCommand{}), 0xFE172F9Fu);
  EXPECT_EQ(compute_crc(LowState{}), 0xD64BB04Au);
  LowCommand c;
  c.mode_machine = 5;
  for (int i = 0; i < 29; ++i) {
    c.motor_cmd[i].mode = 1;
    c.motor_cmd[i].kp = 40.0f;
    c.motor_cmd[i].kd = 1.0f;
  }
  EXPECT_EQ(compute_crc(c), 0x9F6BDEC3u);
}

TEST(Crc, TableFormEqualsBitwiseFormOnRandomMessages) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    LowState s;
    s.tick = rng();
    s.mode_machine = static_cast<uint8_t>(rng());
    for (auto& m : s.motor_state) {
      m.q = std::uniform_real_distribution<float>(-3, 3)(rng);
      m.temperature = {static_cast<int16_t>(rng()), static_cast<int16_t>(rng())};
      m.motorstate = rng();
    }
    const auto w = struct_words(s);
    EXPECT_EQ(compute_crc(s), crc_bitwise(w, w.size() - 1));
  }
}

TEST(Crc, FieldsLandAtTheirCStructOffsets) {
  LowState s;
  s.tick = 0x11223344;
  s.motor_state[0].mode = 0xAB;
  s.motor_state[0].q = 1.0f;
  s.wireless_remote[0] = 0x7F;
  s.crc = 0xCAFEBABE;
  const auto w = struct_words(s);
  EXPECT_EQ(w[3], 0x11223344u);               // version[2], mode bytes + 2 pad, then tick
  EXPECT_EQ(w[(16 + 56) / 4] & 0xFF, 0xABu);  // first motor after the 56-byte IMU
  float q;
  std::memcpy(&q, &w[(16 + 56) / 4 + 1], 4);
  EXPECT_EQ(q, 1.0f);
  EXPECT_EQ(w[(16 + 56 + 35 * 56) / 4] & 0xFF, 0x7Fu);
  EXPECT_EQ(w.back(), 0xCAFEBABEu);
  LowCommand c;
  c.motor_cmd[1].mode = 0x5A;
  EXPECT_EQ(struct_words(c)[(4 + 28) / 4] & 0xFF, 0x5Au);
}
