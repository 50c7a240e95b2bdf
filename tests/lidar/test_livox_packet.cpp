#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "omnidp/lidar/livox_packet.hpp"

using namespace omnidp::lidar;

namespace {

// An encoder written here from the documented byte layout, independent of the library's.
struct TestPacket {
  std::vector<uint8_t> bytes;
  template <typename T>
  void at(size_t off, T v) {
    ASSERT_LE(off + sizeof v, bytes.size());
    std::memcpy(bytes.data() + off, &v, sizeof v);
  }
};

TestPacket header(uint8_t type, uint16_t dot_num, uint16_t udp_cnt, uint64_t t_ns,
                  uint16_t time_interval, size_t point_bytes) {
  TestPacket p;
  p.bytes.assign(36 + dot_num * point_bytes, 0);
  p.at<uint8_t>(0, 0);                                       // version
  p.at<uint16_t>(1, static_cast<uint16_t>(p.bytes.size()));  // length
  p.at<uint16_t>(3, time_interval);
  p.at<uint16_t>(5, dot_num);
  p.at<uint16_t>(7, udp_cnt);
  p.at<uint8_t>(9, 3);  // frame_cnt
  p.at<uint8_t>(10, type);
  p.at<uint8_t>(11, 1);  // time_type
  p.at<uint64_t>(28, t_ns);
  return p;
}

struct Decoded {
  PacketError error;
  LivoxHeader h;
  PointBuffer points;
  std::optional<LivoxImuSample> imu;
};

Decoded decode(LivoxDecoder& d, const std::vector<uint8_t>& bytes) {
  Decoded r;
  r.error = d.decode(bytes, r.h, r.points, r.imu);
  return r;
}

}  // namespace

TEST(LivoxPacket, DecodesCartesianHighMillimetres) {
  TestPacket p = header(1, 3, 7, 1'000'000'000, 300, 14);  // 30 µs span
  const int32_t mm[3][3] = {{1000, -2000, 3}, {0, 0, 0}, {-123456, 65432, 42}};
  for (int i = 0; i < 3; ++i) {
    for (int a = 0; a < 3; ++a) p.at<int32_t>(36 + i * 14 + a * 4, mm[i][a]);
    p.at<uint8_t>(36 + i * 14 + 12, static_cast<uint8_t>(10 + i));
  }
  LivoxDecoder d;
  const Decoded r = decode(d, p.bytes);
  ASSERT_EQ(r.error, PacketError::kNone);
  EXPECT_EQ(r.h.udp_cnt, 7);
  EXPECT_EQ(r.h.time_type, 1);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_FLOAT_EQ(r.points.xyz[0], 1.0f);
  EXPECT_FLOAT_EQ(r.points.xyz[1], -2.0f);
  EXPECT_FLOAT_EQ(r.points.xyz[2], 0.003f);
  EXPECT_FLOAT_EQ(r.points.xyz[6], -123.456f);
  EXPECT_EQ(r.points.reflectivity[2], 12);
  // Points spread over time_interval: 30 µs / 3 points = 10 µs apart.
  EXPECT_EQ(r.points.t_ns[0], 1'000'000'000u);
  EXPECT_EQ(r.points.t_ns[1], 1'000'010'000u);
  EXPECT_EQ(r.points.t_ns[2], 1'000'020'000u);
}

TEST(LivoxPacket, DecodesCartesianLowCentimetres) {
  TestPacket p = header(2, 2, 0, 5, 100, 8);
  p.at<int16_t>(36, 150);
  p.at<int16_t>(38, -75);
  p.at<int16_t>(40, 1);
  p.at<int16_t>(44, -12000);
  LivoxDecoder d;
  const Decoded r = decode(d, p.bytes);
  ASSERT_EQ(r.error, PacketError::kNone);
  EXPECT_FLOAT_EQ(r.points.xyz[0], 1.5f);
  EXPECT_FLOAT_EQ(r.points.xyz[1], -0.75f);
  EXPECT_FLOAT_EQ(r.points.xyz[2], 0.01f);
  EXPECT_FLOAT_EQ(r.points.xyz[3], -120.0f);
}

TEST(LivoxPacket, DecodesSphericalDepthThetaPhi) {
  TestPacket p = header(3, 2, 0, 0, 10, 10);
  p.at<uint32_t>(36, 2000);  // 2 m
  p.at<uint16_t>(40, 9000);  // theta 90° from +z
  p.at<uint16_t>(42, 9000);  // phi 90°: +y
  p.at<uint32_t>(46, 1000);
  p.at<uint16_t>(50, 0);  // straight up
  p.at<uint16_t>(52, 4500);
  LivoxDecoder d;
  const Decoded r = decode(d, p.bytes);
  ASSERT_EQ(r.error, PacketError::kNone);
  EXPECT_NEAR(r.points.xyz[0], 0.0, 1e-6);
  EXPECT_NEAR(r.points.xyz[1], 2.0, 1e-6);
  EXPECT_NEAR(r.points.xyz[2], 0.0, 1e-6);
  EXPECT_NEAR(r.points.xyz[5], 1.0, 1e-6);
}

TEST(LivoxPacket, DecodesImuPackets) {
  TestPacket p = header(0, 1, 0, 77, 0, 24);
  const float v[6] = {0.1f, -0.2f, 0.3f, 0.0f, 0.0f, -1.0f};
  for (int i = 0; i < 6; ++i) p.at<float>(36 + 4 * i, v[i]);
  LivoxDecoder d;
  const Decoded r = decode(d, p.bytes);
  ASSERT_EQ(r.error, PacketError::kNone);
  ASSERT_TRUE(r.imu);
  EXPECT_EQ(r.imu->t_ns, 77u);
  EXPECT_FLOAT_EQ(r.imu->gyro[1], -0.2f);
  EXPECT_FLOAT_EQ(r.imu->acc[2], -1.0f);  // [g], upside-down sensor
  EXPECT_EQ(r.points.size(), 0u);
}

TEST(LivoxPacket, MalformedPacketsAreCountedAndSkipped) {
  LivoxDecoder d({.verify_crc = true});
  auto error = [&](const std::vector<uint8_t>& b) { return decode(d, b).error; };
  EXPECT_EQ(error(std::vector<uint8_t>(20, 0)), PacketError::kTooShort);
  TestPacket p = header(1, 4, 0, 0, 100, 14);
  p.at<uint32_t>(24, livox_crc32(std::span(p.bytes).subspan(36)));
  EXPECT_EQ(error(p.bytes), PacketError::kNone);
  auto longer = p.bytes;
  longer.push_back(0);
  EXPECT_EQ(error(longer), PacketError::kLengthMismatch);
  TestPacket bad_dots = p;
  bad_dots.at<uint16_t>(5, 5);
  EXPECT_EQ(error(bad_dots.bytes), PacketError::kDotNumMismatch);
  TestPacket unknown = p;
  unknown.at<uint8_t>(10, 0x11);  // double echo: not decoded
  EXPECT_EQ(error(unknown.bytes), PacketError::kUnknownType);
  unknown.at<uint8_t>(10, 0x42);
  EXPECT_EQ(error(unknown.bytes), PacketError::kUnknownType);
  TestPacket none = header(1, 0, 0, 0, 0, 14);
  EXPECT_EQ(error(none.bytes), PacketError::kAbsurd);
  TestPacket crc = p;
  crc.at<uint8_t>(40, 0xFF);
  EXPECT_EQ(error(crc.bytes), PacketError::kCrcMismatch);
  EXPECT_EQ(d.stats().packets, 1u);
  EXPECT_EQ(d.stats().skipped_total(), 7u);
  EXPECT_EQ(d.stats().skipped[static_cast<size_t>(PacketError::kUnknownType)], 2u);
}

TEST(LivoxPacket, AbsurdPointsAreDroppedFromValidPackets) {
  TestPacket p = header(1, 2, 0, 0, 10, 14);
  p.at<int32_t>(36, 900'000);  // 900 m: no MID-360 sees that far
  p.at<int32_t>(50, 500);
  LivoxDecoder d;
  const Decoded r = decode(d, p.bytes);
  ASSERT_EQ(r.error, PacketError::kNone);
  EXPECT_EQ(r.points.size(), 1u);
  EXPECT_FLOAT_EQ(r.points.xyz[0], 0.5f);
  EXPECT_EQ(d.stats().absurd_points, 1u);
}

TEST(LivoxPacket, RandomBytesNeverCrash) {
  std::mt19937 rng(9);
  LivoxDecoder d;
  PointBuffer points;
  for (int i = 0; i < 20000; ++i) {
    std::vector<uint8_t> b(rng() % 1500);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    if (b.size() >= 36 && i % 2) {  // half of them with a plausible header
      const uint16_t len = static_cast<uint16_t>(b.size());
      std::memcpy(b.data() + 1, &len, 2);
      b[10] = static_cast<uint8_t>(rng() % 4);
    }
    LivoxHeader h;
    std::optional<LivoxImuSample> imu;
    d.decode(b, h, points, imu);
    points.clear();
  }
  EXPECT_EQ(d.stats().packets + d.stats().skipped_total(), 20000u);
}

TEST(LivoxPacket, LibraryEncoderRoundTripsEveryType) {
  const std::vector<float> xyz{0.5f, -0.25f, 1.0f, 1.2f, 0.3f, -0.4f};
  const std::vector<uint8_t> refl{9, 200};
  for (uint8_t type : {1, 2, 3}) {
    LivoxHeader h;
    h.data_type = type;
    h.timestamp_ns = 123;
    h.time_interval = 50;
    h.udp_cnt = 5;
    const auto bytes = encode_livox_points(h, xyz, refl);
    LivoxDecoder d({.verify_crc = true});
    const Decoded r = decode(d, bytes);
    ASSERT_EQ(r.error, PacketError::kNone) << int(type);
    ASSERT_EQ(r.points.size(), 2u);
    const double tol = type == 2 ? 0.005 : 0.0015;  // cm rounding; spherical angles at 0.01°
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(r.points.xyz[i], xyz[i], tol) << int(type);
    EXPECT_EQ(r.points.reflectivity[1], 200);
    EXPECT_EQ(r.h.udp_cnt, 5);
  }
  LivoxImuSample imu{456, {1, 2, 3}, {0, 0, -1}};
  const auto bytes = encode_livox_imu({}, imu);
  LivoxDecoder d({.verify_crc = true});
  const Decoded r = decode(d, bytes);
  ASSERT_TRUE(r.imu);
  EXPECT_EQ(r.imu->t_ns, 456u);
  EXPECT_EQ(r.imu->gyro[2], 3.0f);
}

TEST(LivoxPacket, Crc32IsZlibs) {
  const char* s = "123456789";
  EXPECT_EQ(livox_crc32({reinterpret_cast<const uint8_t*>(s), 9}), 0xCBF43926u);
}
