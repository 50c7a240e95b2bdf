#pragma once
// Values of the test fixture episodes, as exact functions of the row index, so an independent
// reader (tests/dataset/check_with_h5py.py mirrors these formulas) can verify every element.
// Only + - * / and % on integers: bit-identical in C++ and numpy.

#include <cstdint>

namespace omnidp::test {

inline constexpr int64_t kFixtureStartNs = 1'000'000'000'000'000'000;
inline constexpr int64_t kFixtureFrameDtNs = 100'000'000;   // 10 Hz
inline constexpr int64_t kFixtureProprioDtNs = 2'000'000;   // 500 Hz
inline constexpr int64_t kFixtureCommandDtNs = 20'000'000;  // 50 Hz
inline constexpr int64_t kFixtureCommandStartNs = kFixtureStartNs + 250'000'000;

inline float point_value(int64_t frame, int64_t point, int axis) {
  return static_cast<float>(
      static_cast<double>((frame * 131 + point * 17 + axis * 7) % 2001 - 1000) / 1000.0 * 0.7);
}
inline double q_value(int64_t row, int joint) {
  return static_cast<double>((row * 3 + joint * 11) % 1000) / 500.0 - 1.0;
}
inline double target_value(int64_t row, int action) {
  return static_cast<double>((row * 5 + action * 3) % 628) / 100.0 - 3.14;
}
inline double loco_value(int64_t row, int axis) {
  return static_cast<double>((row + axis) % 10) / 10.0;
}
inline double pose_value(int64_t row, int pose, int element) {
  return static_cast<double>((row * 7 + pose * 5 + element) % 100) / 100.0;
}

}  // namespace omnidp::test
