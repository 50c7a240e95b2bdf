#pragma once
// Reads x, y, z out of a ROS 2 PointCloud2 whatever its layout, as its `fields` describe it.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace omnidp::lidar {

/// A malformed cloud; what() names the field or size that is wrong.
class LidarError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// sensor_msgs/PointField (datatype: 1 INT8, 2 UINT8, 3 INT16, 4 UINT16, 5 INT32, 6 UINT32,
/// 7 FLOAT32, 8 FLOAT64).
struct Pc2Field {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;
  uint32_t count = 1;
};

/// The parts of a PointCloud2 that describe and hold the points.
struct Pc2View {
  uint32_t width = 0;
  uint32_t height = 1;
  uint32_t point_step = 0;  // bytes per point
  uint32_t row_step = 0;    // bytes per row
  bool is_bigendian = false;
  std::span<const Pc2Field> fields;
  std::span<const uint8_t> data;
};

/// Appends width × height points (x, y, z as float) to `xyz`. Throws LidarError when x, y or z
/// is missing, lies outside point_step, has an unknown datatype, or the data is too short.
void decode_pointcloud2(const Pc2View& cloud, std::vector<float>& xyz);

}  // namespace omnidp::lidar
