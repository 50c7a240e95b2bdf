#include "omnidp/lidar/pointcloud2.hpp"

#include <cstring>

namespace omnidp::lidar {
namespace {

size_t datatype_bytes(uint8_t t) {
  switch (t) {
    case 1:
    case 2:
      return 1;
    case 3:
    case 4:
      return 2;
    case 5:
    case 6:
    case 7:
      return 4;
    case 8:
      return 8;
  }
  return 0;
}

template <typename T>
T load(const uint8_t* p, bool swap) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

float read_as_float(const uint8_t* p, uint8_t type, bool swap) {
  switch (type) {
    case 1:
      return static_cast<float>(load<int8_t>(p, false));
    case 2:
      return static_cast<float>(load<uint8_t>(p, false));
    case 3:
      return static_cast<float>(load<int16_t>(p, swap));
    case 4:
      return static_cast<float>(load<uint16_t>(p, swap));
    case 5:
      return static_cast<float>(load<int32_t>(p, swap));
    case 6:
      return static_cast<float>(load<uint32_t>(p, swap));
    case 7:
      return load<float>(p, swap);
    default:
      return static_cast<float>(load<double>(p, swap));
  }
}

}  // namespace

void decode_pointcloud2(const Pc2View& c, std::vector<float>& xyz) {
  const Pc2Field* axes[3] = {nullptr, nullptr, nullptr};
  for (const Pc2Field& f : c.fields)
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a])) axes[a] = &f;
  for (int a = 0; a < 3; ++a) {
    const std::string name(1, "xyz"[a]);
    if (!axes[a]) throw LidarError("PointCloud2: no field '" + name + "'");
    const size_t bytes = datatype_bytes(axes[a]->datatype);
    if (bytes == 0)
      throw LidarError("PointCloud2: field '" + name + "' has unknown datatype " +
                       std::to_string(axes[a]->datatype));
    if (axes[a]->offset + bytes > c.point_step)
      throw LidarError("PointCloud2: field '" + name + "' at offset " +
                       std::to_string(axes[a]->offset) + " does not fit point_step " +
                       std::to_string(c.point_step));
  }
  const uint64_t rows = c.height, cols = c.width;
  if (c.row_step < cols * c.point_step)
    throw LidarError("PointCloud2: row_step " + std::to_string(c.row_step) + " < width " +
                     std::to_string(cols) + " x point_step " + std::to_string(c.point_step));
  if (rows > 0 && c.data.size() < (rows - 1) * c.row_step + cols * c.point_step)
    throw LidarError("PointCloud2: data has " + std::to_string(c.data.size()) +
                     " bytes, fewer than height x row_step");
  const bool swap = c.is_bigendian;  // our hosts are little-endian
  xyz.reserve(xyz.size() + rows * cols * 3);
  for (uint64_t r = 0; r < rows; ++r) {
    const uint8_t* row = c.data.data() + r * c.row_step;
    for (uint64_t i = 0; i < cols; ++i) {
      const uint8_t* p = row + i * c.point_step;
      for (int a = 0; a < 3; ++a)
        xyz.push_back(read_as_float(p + axes[a]->offset, axes[a]->datatype, swap));
    }
  }
}

}  // namespace omnidp::lidar
