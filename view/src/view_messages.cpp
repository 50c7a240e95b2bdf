#include "omnidp/view/view_messages.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

namespace omnidp::view {

namespace {

using json = nlohmann::json;

template <typename T>
void put(std::string& out, size_t at, T v) {
  static_assert(std::endian::native == std::endian::little, "the view messages are little-endian");
  std::memcpy(out.data() + at, &v, sizeof v);
}

template <typename T>
T get(std::span<const uint8_t> in, size_t at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof v);
  return v;
}

// A LiDAR return: finite, not all zero (no return), within 1 km (a MID-360 reaches 70 m).
bool valid_point(const float* p) {
  constexpr float kMaxRangeM = 1000;
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]) &&
         std::fabs(p[0]) <= kMaxRangeM && std::fabs(p[1]) <= kMaxRangeM &&
         std::fabs(p[2]) <= kMaxRangeM && (p[0] != 0 || p[1] != 0 || p[2] != 0);
}

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json optional_number(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? json(*v) : json(nullptr);
}

}  // namespace

void encode_cloud(CloudKind kind, int64_t t_ns, std::span<const float> xyz, size_t max_points,
                  float crop_radius_m, std::string& out) {
  if (max_points == 0) throw ViewError("cloud: max_points must be > 0");
  if (xyz.size() % 3 != 0)
    throw ViewError("cloud: " + std::to_string(xyz.size()) + " values are not x, y, z triples");
  const size_t n = xyz.size() / 3;
  size_t valid = 0;
  float extent = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* p = &xyz[3 * i];
    if (!valid_point(p)) continue;
    ++valid;
    extent = std::max({extent, std::fabs(p[0]), std::fabs(p[1]), std::fabs(p[2])});
  }
  // Every k-th valid point: a uniform thinning that keeps the scan's coverage.
  const size_t stride = valid > max_points ? (valid + max_points - 1) / max_points : 1;
  const size_t count = (valid + stride - 1) / stride;
  // 1 mm unless a point needs more range than int16 gives: then whole millimetres more
  // (in double: the scale never comes out below extent / 32767).
  const double scale = std::max(1.0, std::ceil(static_cast<double>(extent) / 32.767)) * 0.001;
  out.assign(kCloudHeaderBytes + count * 6, '\0');
  std::memcpy(out.data(), "ODVC", 4);
  out[4] = static_cast<char>(kCloudVersion);
  out[5] = static_cast<char>(kind);
  put<int64_t>(out, 8, t_ns);
  put<uint32_t>(out, 16, static_cast<uint32_t>(count));
  put<uint32_t>(out, 20, static_cast<uint32_t>(n));
  put<float>(out, 24, static_cast<float>(scale));
  put<float>(out, 28, kind == CloudKind::kCropped ? crop_radius_m : NAN);
  size_t at = kCloudHeaderBytes, seen = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* p = &xyz[3 * i];
    if (!valid_point(p)) continue;
    if (seen++ % stride != 0) continue;
    for (int k = 0; k < 3; ++k) {
      const long q = std::lround(static_cast<double>(p[k]) / scale);
      put<int16_t>(out, at, static_cast<int16_t>(std::clamp(q, -32767L, 32767L)));
      at += 2;
    }
  }
}

CloudMessage decode_cloud(std::span<const uint8_t> in) {
  if (in.size() < kCloudHeaderBytes)
    throw ViewError("cloud: " + std::to_string(in.size()) + " bytes, shorter than the header (" +
                    std::to_string(kCloudHeaderBytes) + ")");
  if (std::memcmp(in.data(), "ODVC", 4) != 0) throw ViewError("cloud: not a cloud (magic)");
  if (in[4] != kCloudVersion)
    throw ViewError("cloud: version " + std::to_string(in[4]) + " (known: 1)");
  CloudMessage m;
  if (in[5] != 1 && in[5] != 2) throw ViewError("cloud: unknown kind " + std::to_string(in[5]));
  m.kind = static_cast<CloudKind>(in[5]);
  m.t_ns = get<int64_t>(in, 8);
  const auto count = get<uint32_t>(in, 16);
  m.raw_points = get<uint32_t>(in, 20);
  m.scale_m = get<float>(in, 24);
  m.crop_radius_m = get<float>(in, 28);
  if (!(m.scale_m > 0) || !std::isfinite(m.scale_m))
    throw ViewError("cloud: scale_m must be a positive number");
  if (in.size() != kCloudHeaderBytes + size_t{count} * 6)
    throw ViewError("cloud: " + std::to_string(count) + " points need " +
                    std::to_string(kCloudHeaderBytes + size_t{count} * 6) + " bytes, got " +
                    std::to_string(in.size()));
  m.xyz.resize(size_t{count} * 3);
  for (size_t i = 0; i < m.xyz.size(); ++i)
    m.xyz[i] = static_cast<float>(get<int16_t>(in, kCloudHeaderBytes + 2 * i)) * m.scale_m;
  return m;
}

RobotViewModel RobotViewModel::make(const robot::RobotModel& model) {
  RobotViewModel m;
  m.model = &model;
  m.pelvis = model.require_link("imu_in_pelvis");
  m.torso = model.require_link("torso_link");
  m.lidar = model.require_link("mid360_link");
  const char* side[2] = {"left", "right"};
  for (int a = 0; a < 2; ++a) {
    const std::string s = side[a];
    m.sole[a] = model.require_link(s + "_ankle_roll_link");
    m.arm_links[a] = {model.require_link(s + "_shoulder_pitch_link"),
                      model.require_link(s + "_elbow_link"),
                      model.require_link(s + "_wrist_yaw_link")};
  }
  return m;
}

RobotView robot_view(const RobotViewModel& m, robot::KinematicsData& data,
                     const robot::RobotState& measured,
                     const std::array<std::optional<Eigen::Isometry3d>, 2>& torso_T_target,
                     const std::array<bool, 2>& engaged, const std::array<bool, 2>& ik_ok) {
  RobotView v;
  v.t_ns = measured.t_ns;
  v.engaged = engaged;
  v.ik_ok = ik_ok;
  robot::forward_kinematics(*m.model, measured.q, data);
  const auto& root_T = data.root_T_link;  // root: the pelvis
  // The IMU's orientation in the world, its yaw dropped: the pelvis' tilt over the floor.
  const auto& q = measured.imu_quat;
  Eigen::Quaterniond world_q_imu(q[0], q[1], q[2], q[3]);
  if (!(world_q_imu.norm() > 0.5) || !std::isfinite(world_q_imu.norm()))
    world_q_imu = Eigen::Quaterniond::Identity();  // not heard: upright (the page says so)
  world_q_imu.normalize();
  const Eigen::Matrix3d world_R_root =
      world_q_imu.toRotationMatrix() * root_T[m.pelvis].linear().transpose();
  const Eigen::Vector3d heading = world_R_root.col(0);
  const double yaw = std::atan2(heading.y(), heading.x());
  Eigen::Isometry3d floor_T_root = Eigen::Isometry3d::Identity();
  floor_T_root.linear() =
      Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * world_R_root;
  double lowest = INFINITY;
  for (int a = 0; a < 2; ++a)
    lowest = std::min(lowest, (floor_T_root * root_T[m.sole[a]].translation()).z());
  v.pelvis_height_m = -lowest + m.sole_below_ankle_m;
  floor_T_root.translation() = Eigen::Vector3d(0, 0, v.pelvis_height_m);
  v.floor_T_lidar = floor_T_root * root_T[m.lidar];
  if (m.lidar_upside_down)
    v.floor_T_lidar.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  const Eigen::Isometry3d floor_T_torso = floor_T_root * root_T[m.torso];
  for (int a = 0; a < 2; ++a) {
    for (int k = 0; k < 3; ++k)
      v.arm[a][k] = floor_T_root * root_T[m.arm_links[a][k]].translation();
    v.arm[a][3] = floor_T_root * (root_T[m.arm_links[a][2]] * m.ee_offset_m);
    if (torso_T_target[a] && engaged[a])
      v.target[a] = floor_T_torso * torso_T_target[a]->translation();
  }
  return v;
}

std::string robot_message(const RobotView& v) {
  json m = {{"type", "robot"}, {"t_ns", v.t_ns}};
  const Eigen::Matrix4d T = v.floor_T_lidar.matrix();
  json mat = json::array();
  for (int i = 0; i < 16; ++i) mat.push_back(T.data()[i]);  // column-major, as WebGL takes it
  m["floor_T_lidar"] = mat;
  m["pelvis_height_m"] = optional_number(v.pelvis_height_m);
  json arms = json::array(), targets = json::array();
  for (int a = 0; a < 2; ++a) {
    json chain = json::array();
    for (const auto& p : v.arm[a]) chain.push_back(vec(p));
    arms.push_back(chain);
    targets.push_back(v.target[a] ? vec(*v.target[a]) : json(nullptr));
  }
  m["arms"] = arms;
  m["targets"] = targets;
  m["engaged"] = {v.engaged[0], v.engaged[1]};
  m["ik_ok"] = {v.ik_ok[0], v.ik_ok[1]};
  return m.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string hud_message(const HudState& h) {
  json m = {{"type", "hud"},
            {"recording", h.recording},
            {"episode", h.episode},
            {"episode_s", h.episode_s},
            {"saved", h.saved},
            {"discarded", h.discarded},
            {"failed", h.failed},
            {"robot_ok", h.robot_ok},
            {"stale", h.stale},
            {"lidar_hz", optional_number(h.lidar_hz)},
            {"ik_ok_share", optional_number(h.ik_ok_share)},
            {"xr_to_wire_p50_ms", optional_number(h.xr_to_wire_p50_ms)},
            {"xr_to_wire_p99_ms", optional_number(h.xr_to_wire_p99_ms)},
            {"loop_hz", optional_number(h.loop_hz)},
            {"phase", h.phase},
            {"warnings", h.warnings},
            {"last_save", h.last_save},
            {"disk_free_gb", optional_number(h.disk_free_gb)}};
  return m.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace omnidp::view
