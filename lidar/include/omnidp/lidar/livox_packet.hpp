#pragma once
// Livox SDK2 point-cloud and IMU UDP packets of the MID-360 (docs/lidar.md): decoding and
// encoding, pure functions without I/O.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace omnidp::lidar {

inline constexpr uint16_t kLivoxPointPort = 56301;  // host port of point-cloud packets
inline constexpr uint16_t kLivoxImuPort = 56401;    // host port of IMU packets
inline constexpr size_t kLivoxHeaderBytes = 36;

enum class LivoxDataType : uint8_t {
  kImu = 0x00,
  kCartesianHigh = 0x01,  // int32 x, y, z [mm], reflectivity, tag: 14 bytes
  kCartesianLow = 0x02,   // int16 x, y, z [cm], reflectivity, tag: 8 bytes
  kSpherical = 0x03,      // uint32 depth [mm], uint16 theta, phi [0.01°], refl, tag: 10 bytes
};

/// Bytes per point of a data type; 0 for types we do not decode.
size_t livox_point_bytes(uint8_t data_type);

/// The 36-byte header of every point/IMU packet (little-endian, packed).
struct LivoxHeader {
  uint8_t version = 0;
  uint16_t length = 0;         // whole datagram, header included [bytes]
  uint16_t time_interval = 0;  // time the packet's points span [0.1 µs]
  uint16_t dot_num = 0;        // points in the packet
  uint16_t udp_cnt = 0;        // packet counter, wraps at 65536
  uint8_t frame_cnt = 0;
  uint8_t data_type = 0;      // LivoxDataType
  uint8_t time_type = 0;      // 0 free-running, 1 PTP/gPTP, 2 GPS (sync source)
  uint32_t crc32 = 0;         // CRC-32 (zlib) of the data after the header
  uint64_t timestamp_ns = 0;  // time of the first point, sensor clock [ns]
};

/// One IMU packet: gyro [rad/s], acceleration [g] as the sensor reports it.
struct LivoxImuSample {
  uint64_t t_ns = 0;  // sensor clock [ns]
  std::array<float, 3> gyro{};
  std::array<float, 3> acc{};
};

/// Why a packet was skipped.
enum class PacketError {
  kNone,
  kTooShort,        // fewer bytes than a header
  kLengthMismatch,  // header length field differs from the datagram size
  kDotNumMismatch,  // payload size differs from dot_num × point size
  kUnknownType,     // data type we do not decode
  kAbsurd,          // impossible header values (no points, > 2000 points, zero time span)
  kCrcMismatch,     // only when CRC checking is on
};
const char* to_string(PacketError e);

/// Points appended by the decoder, structure of arrays.
struct PointBuffer {
  std::vector<float> xyz;      // [m], sensor frame
  std::vector<uint64_t> t_ns;  // per point, sensor clock [ns]
  std::vector<uint8_t> reflectivity;
  size_t size() const { return t_ns.size(); }
  void clear() {
    xyz.clear();
    t_ns.clear();
    reflectivity.clear();
  }
};

struct LivoxDecoderOptions {
  bool verify_crc = false;   // the SDK and ROS driver do not check it either
  double max_range_m = 200;  // points farther than this are absurd (MID-360: 70 m)
};

struct LivoxDecodeStats {
  uint64_t packets = 0;  // decoded
  uint64_t imu_packets = 0;
  uint64_t points = 0;                // appended
  uint64_t absurd_points = 0;         // dropped inside otherwise valid packets
  std::array<uint64_t, 7> skipped{};  // by PacketError
  uint64_t skipped_total() const;
};

/// Decodes datagrams; never throws on bad input, counts and skips it instead.
class LivoxDecoder {
 public:
  explicit LivoxDecoder(LivoxDecoderOptions options = {}) : options_(options) {}
  /// Point packets append to `points`; an IMU packet fills `imu`. Returns kNone on success.
  PacketError decode(std::span<const uint8_t> datagram, LivoxHeader& header, PointBuffer& points,
                     std::optional<LivoxImuSample>& imu);
  const LivoxDecodeStats& stats() const { return stats_; }

 private:
  LivoxDecoderOptions options_;
  LivoxDecodeStats stats_;
};

/// Reads the header only (no checks beyond the size).
bool parse_livox_header(std::span<const uint8_t> datagram, LivoxHeader& header);

/// Encodes a point packet: header fields as given except length, dot_num and crc32, which are
/// computed. `xyz` in metres, rounded to the type's unit (spherical: from x, y, z).
std::vector<uint8_t> encode_livox_points(LivoxHeader header, std::span<const float> xyz,
                                         std::span<const uint8_t> reflectivity);
/// Encodes an IMU packet (data type 0, one sample).
std::vector<uint8_t> encode_livox_imu(LivoxHeader header, const LivoxImuSample& imu);

/// CRC-32 as zlib computes it (poly 0x04C11DB7 reflected, init and final XOR 0xFFFFFFFF).
uint32_t livox_crc32(std::span<const uint8_t> data);

}  // namespace omnidp::lidar
