#include "omnidp/lidar/livox_packet.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace omnidp::lidar {
namespace {

template <typename T>
T get(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // the wire is little-endian, as is every host we build for
  return v;
}
template <typename T>
void put(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

constexpr std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kCrcTable = make_crc_table();

void write_header(uint8_t* p, const LivoxHeader& h) {
  p[0] = h.version;
  put(p + 1, h.length);
  put(p + 3, h.time_interval);
  put(p + 5, h.dot_num);
  put(p + 7, h.udp_cnt);
  p[9] = h.frame_cnt;
  p[10] = h.data_type;
  p[11] = h.time_type;
  std::memset(p + 12, 0, 12);
  put(p + 24, h.crc32);
  put(p + 28, h.timestamp_ns);
}

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

size_t livox_point_bytes(uint8_t data_type) {
  switch (static_cast<LivoxDataType>(data_type)) {
    case LivoxDataType::kCartesianHigh:
      return 14;
    case LivoxDataType::kCartesianLow:
      return 8;
    case LivoxDataType::kSpherical:
      return 10;
    case LivoxDataType::kImu:
      return 24;
  }
  return 0;
}

const char* to_string(PacketError e) {
  switch (e) {
    case PacketError::kNone:
      return "ok";
    case PacketError::kTooShort:
      return "shorter than the 36-byte header";
    case PacketError::kLengthMismatch:
      return "length field differs from the datagram size";
    case PacketError::kDotNumMismatch:
      return "payload size differs from dot_num x point size";
    case PacketError::kUnknownType:
      return "unknown data type";
    case PacketError::kAbsurd:
      return "impossible header values";
    case PacketError::kCrcMismatch:
      return "CRC-32 mismatch";
  }
  return "?";
}

uint64_t LivoxDecodeStats::skipped_total() const {
  uint64_t n = 0;
  for (uint64_t s : skipped) n += s;
  return n;
}

uint32_t livox_crc32(std::span<const uint8_t> data) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint8_t b : data) c = kCrcTable[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

bool parse_livox_header(std::span<const uint8_t> d, LivoxHeader& h) {
  if (d.size() < kLivoxHeaderBytes) return false;
  const uint8_t* p = d.data();
  h.version = p[0];
  h.length = get<uint16_t>(p + 1);
  h.time_interval = get<uint16_t>(p + 3);
  h.dot_num = get<uint16_t>(p + 5);
  h.udp_cnt = get<uint16_t>(p + 7);
  h.frame_cnt = p[9];
  h.data_type = p[10];
  h.time_type = p[11];
  h.crc32 = get<uint32_t>(p + 24);
  h.timestamp_ns = get<uint64_t>(p + 28);
  return true;
}

PacketError LivoxDecoder::decode(std::span<const uint8_t> d, LivoxHeader& h, PointBuffer& out,
                                 std::optional<LivoxImuSample>& imu) {
  imu.reset();
  auto fail = [&](PacketError e) {
    stats_.skipped[static_cast<size_t>(e)]++;
    return e;
  };
  if (!parse_livox_header(d, h)) return fail(PacketError::kTooShort);
  if (h.length != d.size()) return fail(PacketError::kLengthMismatch);
  const size_t point_bytes = livox_point_bytes(h.data_type);
  if (point_bytes == 0) return fail(PacketError::kUnknownType);
  const bool is_imu = h.data_type == static_cast<uint8_t>(LivoxDataType::kImu);
  if (h.dot_num == 0 || h.dot_num > 2000 || (is_imu && h.dot_num != 1))
    return fail(PacketError::kAbsurd);
  const std::span<const uint8_t> payload = d.subspan(kLivoxHeaderBytes);
  if (payload.size() != h.dot_num * point_bytes) return fail(PacketError::kDotNumMismatch);
  if (options_.verify_crc && livox_crc32(payload) != h.crc32)
    return fail(PacketError::kCrcMismatch);

  const uint8_t* p = payload.data();
  if (is_imu) {
    LivoxImuSample s;
    s.t_ns = h.timestamp_ns;
    for (int i = 0; i < 3; ++i) {
      s.gyro[i] = get<float>(p + 4 * i);
      s.acc[i] = get<float>(p + 12 + 4 * i);
    }
    for (float v : s.gyro)
      if (!std::isfinite(v)) return fail(PacketError::kAbsurd);
    for (float v : s.acc)
      if (!std::isfinite(v)) return fail(PacketError::kAbsurd);
    imu = s;
    stats_.packets++;
    stats_.imu_packets++;
    return PacketError::kNone;
  }

  // Per-point time: the packet's points are spread evenly over time_interval.
  const double dt_ns = h.time_interval * 100.0 / h.dot_num;
  const double max_r = options_.max_range_m;
  const size_t before = out.size();
  out.xyz.reserve(out.xyz.size() + 3 * h.dot_num);
  for (size_t i = 0; i < h.dot_num; ++i, p += point_bytes) {
    float x, y, z;
    uint8_t refl;
    switch (static_cast<LivoxDataType>(h.data_type)) {
      case LivoxDataType::kCartesianHigh:
        x = get<int32_t>(p) * 1e-3f;
        y = get<int32_t>(p + 4) * 1e-3f;
        z = get<int32_t>(p + 8) * 1e-3f;
        refl = p[12];
        break;
      case LivoxDataType::kCartesianLow:
        x = get<int16_t>(p) * 1e-2f;
        y = get<int16_t>(p + 2) * 1e-2f;
        z = get<int16_t>(p + 4) * 1e-2f;
        refl = p[6];
        break;
      default: {  // spherical: theta from +z, phi azimuth
        const double r = get<uint32_t>(p) * 1e-3;
        const double theta = get<uint16_t>(p + 4) * 0.01 * kDeg;
        const double phi = get<uint16_t>(p + 6) * 0.01 * kDeg;
        if (theta > std::numbers::pi + 1e-9 || phi > 2 * std::numbers::pi + 1e-9 || r > max_r) {
          stats_.absurd_points++;
          continue;
        }
        x = static_cast<float>(r * std::sin(theta) * std::cos(phi));
        y = static_cast<float>(r * std::sin(theta) * std::sin(phi));
        z = static_cast<float>(r * std::cos(theta));
        refl = p[8];
        break;
      }
    }
    if (std::abs(x) > max_r || std::abs(y) > max_r || std::abs(z) > max_r) {
      stats_.absurd_points++;
      continue;
    }
    out.xyz.insert(out.xyz.end(), {x, y, z});
    out.t_ns.push_back(h.timestamp_ns + static_cast<uint64_t>(i * dt_ns));
    out.reflectivity.push_back(refl);
  }
  stats_.packets++;
  stats_.points += out.size() - before;
  return PacketError::kNone;
}

std::vector<uint8_t> encode_livox_points(LivoxHeader h, std::span<const float> xyz,
                                         std::span<const uint8_t> refl) {
  const size_t n = xyz.size() / 3;
  const size_t pb = livox_point_bytes(h.data_type);
  std::vector<uint8_t> out(kLivoxHeaderBytes + n * pb, 0);
  uint8_t* p = out.data() + kLivoxHeaderBytes;
  for (size_t i = 0; i < n; ++i, p += pb) {
    const float x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
    const uint8_t r = i < refl.size() ? refl[i] : 0;
    switch (static_cast<LivoxDataType>(h.data_type)) {
      case LivoxDataType::kCartesianHigh:
        put(p, static_cast<int32_t>(std::lround(x * 1e3)));
        put(p + 4, static_cast<int32_t>(std::lround(y * 1e3)));
        put(p + 8, static_cast<int32_t>(std::lround(z * 1e3)));
        p[12] = r;
        break;
      case LivoxDataType::kCartesianLow:
        put(p, static_cast<int16_t>(std::lround(x * 1e2)));
        put(p + 2, static_cast<int16_t>(std::lround(y * 1e2)));
        put(p + 4, static_cast<int16_t>(std::lround(z * 1e2)));
        p[6] = r;
        break;
      case LivoxDataType::kSpherical: {
        const double range = std::sqrt(double(x) * x + double(y) * y + double(z) * z);
        double theta = range > 0 ? std::acos(std::clamp(z / range, -1.0, 1.0)) : 0.0;
        double phi = std::atan2(double(y), double(x));
        if (phi < 0) phi += 2 * std::numbers::pi;
        put(p, static_cast<uint32_t>(std::lround(range * 1e3)));
        put(p + 4, static_cast<uint16_t>(std::lround(theta / kDeg * 100)));
        put(p + 6, static_cast<uint16_t>(std::lround(phi / kDeg * 100) % 36000));
        p[8] = r;
        break;
      }
      default:
        break;
    }
  }
  h.length = static_cast<uint16_t>(out.size());
  h.dot_num = static_cast<uint16_t>(n);
  h.crc32 = livox_crc32(std::span(out).subspan(kLivoxHeaderBytes));
  write_header(out.data(), h);
  return out;
}

std::vector<uint8_t> encode_livox_imu(LivoxHeader h, const LivoxImuSample& imu) {
  std::vector<uint8_t> out(kLivoxHeaderBytes + 24, 0);
  for (int i = 0; i < 3; ++i) {
    put(out.data() + kLivoxHeaderBytes + 4 * i, imu.gyro[i]);
    put(out.data() + kLivoxHeaderBytes + 12 + 4 * i, imu.acc[i]);
  }
  h.data_type = static_cast<uint8_t>(LivoxDataType::kImu);
  h.length = static_cast<uint16_t>(out.size());
  h.dot_num = 1;
  h.timestamp_ns = imu.t_ns;
  h.crc32 = livox_crc32(std::span(out).subspan(kLivoxHeaderBytes));
  write_header(out.data(), h);
  return out;
}

}  // namespace omnidp::lidar
