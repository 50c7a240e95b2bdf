// Livox SDK2 UDP packets of the MID-360 (lidar/livox_packet.hpp): the decoder never throws; it
// counts and skips what it cannot use. The first byte picks CRC checking on or off.
#include <cmath>

#include "fuzz_support.hpp"
#include "omnidp/lidar/livox_packet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp::lidar;
  if (size == 0) return 0;
  LivoxDecoderOptions options;
  options.verify_crc = data[0] & 1;
  LivoxDecoder decoder(options);
  LivoxHeader header;
  PointBuffer points;
  std::optional<LivoxImuSample> imu;
  const auto e = decoder.decode(std::span<const uint8_t>(data + 1, size - 1), header, points, imu);
  FUZZ_CHECK(points.xyz.size() == 3 * points.size() && points.reflectivity.size() == points.size(),
             "point buffer arrays differ in length");
  for (float v : points.xyz)
    FUZZ_CHECK(std::isfinite(v) && std::abs(v) <= options.max_range_m, "a decoded point is absurd");
  if (e != PacketError::kNone)
    FUZZ_CHECK(points.size() == 0 && !imu, "a skipped packet left points");
  const auto& s = decoder.stats();
  FUZZ_CHECK(s.packets + s.skipped_total() == 1 && s.imu_packets == (imu ? 1u : 0u),
             "a packet counted other than once");
  return 0;
}
