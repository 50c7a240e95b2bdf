#include "omnidp/robot/crc.hpp"

#include <array>
#include <bit>
#include <cstring>

namespace omnidp::robot {
namespace {

static_assert(std::endian::native == std::endian::little, "the SDK layout is little-endian");

constexpr uint32_t kPoly = 0x04C11DB7;

// Feeding a word MSB first equals CRC-32/MPEG-2 over its four bytes, high byte first: table form.
constexpr std::array<uint32_t, 256> make_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i << 24;
    for (int b = 0; b < 8; ++b) c = (c & 0x80000000u) ? (c << 1) ^ kPoly : c << 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kTable = make_table();

class Packer {
 public:
  explicit Packer(size_t bytes) : buf_(bytes, 0) {}
  template <typename T>
  void put(const T& v) {
    align(alignof(T));
    std::memcpy(buf_.data() + pos_, &v, sizeof(T));
    pos_ += sizeof(T);
  }
  template <typename T, size_t N>
  void put(const std::array<T, N>& a) {
    for (const T& v : a) put(v);
  }
  void align(size_t a) { pos_ = (pos_ + a - 1) / a * a; }
  std::vector<uint32_t> words() const {
    std::vector<uint32_t> w(buf_.size() / 4);
    std::memcpy(w.data(), buf_.data(), w.size() * 4);
    return w;
  }
  size_t pos() const { return pos_; }

 private:
  std::vector<uint8_t> buf_;
  size_t pos_ = 0;
};

void put_imu(Packer& p, const ImuState& imu) {
  p.put(imu.quaternion);
  p.put(imu.gyroscope);
  p.put(imu.accelerometer);
  p.put(imu.rpy);
  p.put(imu.temperature);
  p.align(4);
}

}  // namespace

uint32_t unitree_crc32(std::span<const uint32_t> words) {
  uint32_t crc = 0xFFFFFFFFu;
  for (uint32_t w : words)
    for (int shift = 24; shift >= 0; shift -= 8)
      crc = (crc << 8) ^ kTable[((crc >> 24) ^ (w >> shift)) & 0xFF];
  return crc;
}

std::vector<uint32_t> struct_words(const LowCommand& cmd) {
  Packer p(kLowCommandBytes);
  p.put(cmd.mode_pr);
  p.put(cmd.mode_machine);
  for (const MotorCommand& m : cmd.motor_cmd) {
    p.align(4);  // struct MotorCmd_ is 4-byte aligned
    p.put(m.mode);
    p.put(m.q);
    p.put(m.dq);
    p.put(m.tau);
    p.put(m.kp);
    p.put(m.kd);
    p.put(m.reserve);
  }
  p.align(4);
  p.put(cmd.reserve);
  p.put(cmd.crc);
  return p.words();
}

std::vector<uint32_t> struct_words(const LowState& s) {
  Packer p(kLowStateBytes);
  p.put(s.version);
  p.put(s.mode_pr);
  p.put(s.mode_machine);
  p.put(s.tick);
  put_imu(p, s.imu_state);
  for (const MotorState& m : s.motor_state) {
    p.align(4);
    p.put(m.mode);
    p.put(m.q);
    p.put(m.dq);
    p.put(m.ddq);
    p.put(m.tau_est);
    p.put(m.temperature);
    p.put(m.vol);
    p.put(m.sensor);
    p.put(m.motorstate);
    p.put(m.reserve);
  }
  p.align(4);
  p.put(s.wireless_remote);
  p.put(s.reserve);
  p.put(s.crc);
  return p.words();
}

uint32_t compute_crc(const LowCommand& cmd) {
  const auto w = struct_words(cmd);
  return unitree_crc32(std::span(w).first(w.size() - 1));
}

uint32_t compute_crc(const LowState& state) {
  const auto w = struct_words(state);
  return unitree_crc32(std::span(w).first(w.size() - 1));
}

}  // namespace omnidp::robot
