// ROS 2 PointCloud2 decoding (lidar/pointcloud2.hpp): the layout (width, height, steps, fields)
// comes from the first bytes of the input, the data from the rest.
#include "fuzz_support.hpp"
#include "omnidp/lidar/pointcloud2.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  fuzz::Bytes in(data, size);
  lidar::Pc2View cloud;
  cloud.width = in.u16();
  cloud.height = in.u8();
  cloud.point_step = in.u16();
  cloud.row_step = in.u32();
  cloud.is_bigendian = in.u8() & 1;
  std::vector<lidar::Pc2Field> fields(in.u8() % 6);
  for (auto& f : fields) {
    f.name = std::string(in.text(3));
    f.offset = in.u16();
    f.datatype = in.u8();
    f.count = in.u8();
  }
  cloud.fields = fields;
  cloud.data = in.rest();
  std::vector<float> xyz;
  try {
    lidar::decode_pointcloud2(cloud, xyz);
    FUZZ_CHECK(xyz.size() == 3ull * cloud.width * cloud.height,
               "points decoded differ from width x height");
  } catch (const lidar::LidarError&) {
  }
  return 0;
}
