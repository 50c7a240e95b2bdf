#include <gtest/gtest.h>

#include <cstring>

#include "omnidp/lidar/pointcloud2.hpp"

using namespace omnidp::lidar;

namespace {
template <typename T>
void put(std::vector<uint8_t>& d, size_t off, T v, bool big = false) {
  uint8_t b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  if (big) std::reverse(b, b + sizeof v);
  std::memcpy(d.data() + off, b, sizeof v);
}
}  // namespace

TEST(PointCloud2, ReadsTheLivoxDriverLayout) {
  // livox_ros_driver2: x y z intensity float32, tag line uint8, timestamp float64; 26 bytes.
  const std::vector<Pc2Field> fields{{"x", 0, 7, 1},          {"y", 4, 7, 1},    {"z", 8, 7, 1},
                                     {"intensity", 12, 7, 1}, {"tag", 16, 2, 1}, {"line", 17, 2, 1},
                                     {"timestamp", 18, 8, 1}};
  std::vector<uint8_t> data(26 * 2, 0);
  put(data, 0, 1.5f);
  put(data, 4, -2.0f);
  put(data, 8, 0.25f);
  put(data, 26 + 8, 9.0f);
  Pc2View v{2, 1, 26, 52, false, fields, data};
  std::vector<float> xyz;
  decode_pointcloud2(v, xyz);
  EXPECT_EQ(xyz, (std::vector<float>{1.5f, -2.0f, 0.25f, 0.0f, 0.0f, 9.0f}));
}

TEST(PointCloud2, ReadsDoublesReorderedFieldsRowPaddingAndBigEndian) {
  const std::vector<Pc2Field> fields{{"z", 0, 8, 1}, {"x", 8, 8, 1}, {"y", 16, 8, 1}};
  // 2 rows x 1 point, 24-byte points, rows padded to 32 bytes, big-endian.
  std::vector<uint8_t> data(64, 0);
  put(data, 0, 3.0, true);
  put(data, 8, 1.0, true);
  put(data, 16, 2.0, true);
  put(data, 32 + 8, -1.0, true);
  Pc2View v{1, 2, 24, 32, true, fields, data};
  std::vector<float> xyz;
  decode_pointcloud2(v, xyz);
  EXPECT_EQ(xyz, (std::vector<float>{1.0f, 2.0f, 3.0f, -1.0f, 0.0f, 0.0f}));
}

TEST(PointCloud2, BadLayoutsAreClearErrors) {
  std::vector<uint8_t> data(16, 0);
  auto message = [&](std::vector<Pc2Field> fields, uint32_t step, uint32_t width) {
    Pc2View v{width, 1, step, step * width, false, fields, data};
    std::vector<float> xyz;
    try {
      decode_pointcloud2(v, xyz);
    } catch (const LidarError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({{"x", 0, 7, 1}, {"y", 4, 7, 1}}, 16, 1), "PointCloud2: no field 'z'");
  EXPECT_EQ(message({{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 14, 7, 1}}, 16, 1),
            "PointCloud2: field 'z' at offset 14 does not fit point_step 16");
  EXPECT_EQ(message({{"x", 0, 9, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}, 16, 1),
            "PointCloud2: field 'x' has unknown datatype 9");
  EXPECT_NE(message({{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}, 16, 2).find("fewer than"),
            std::string::npos);
}
