#include "omnidp/sim/synthetic_episode.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::sim {

using namespace omnidp::dataset;
namespace {

struct Box {
  double lo[3], hi[3];
};
struct Sphere {
  double c[3], r;
};

// Scene in the LiDAR frame (x forward, z up; sensor at the head, table below and ahead).
const double kTableZ = -0.45;  // table top [m]
const Box kTable{{0.25, -0.7, -1.2}, {1.1, 0.7, kTableZ}};
const Box kBoxes[] = {
    {{0.45, -0.25, kTableZ}, {0.60, -0.10, kTableZ + 0.12}},
    {{0.55, 0.15, kTableZ}, {0.75, 0.30, kTableZ + 0.08}},
    {{-0.30, -1.0, -1.2}, {0.05, -0.55, -0.20}},  // shelf beside the robot
};
const Sphere kCups[] = {{{0.50, 0.05, kTableZ + 0.05}, 0.045},
                        {{0.70, -0.35, kTableZ + 0.05}, 0.04}};
const double kFloorZ = -1.25;

// Ray/box slab test: nearest positive hit distance, or infinity.
double hit_box(const double o[3], const double d[3], const Box& b) {
  double t0 = 0.0, t1 = 1e9;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (o[i] < b.lo[i] || o[i] > b.hi[i]) return INFINITY;
      continue;
    }
    double a = (b.lo[i] - o[i]) / d[i], c = (b.hi[i] - o[i]) / d[i];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return INFINITY;
  }
  return t0 > 0 ? t0 : INFINITY;
}

double hit_sphere(const double o[3], const double d[3], const Sphere& s) {
  const double oc[3] = {o[0] - s.c[0], o[1] - s.c[1], o[2] - s.c[2]};
  const double b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
  const double c = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - s.r * s.r;
  const double disc = b * b - c;
  if (disc < 0) return INFINITY;
  const double t = -b - std::sqrt(disc);
  return t > 0 ? t : INFINITY;
}

}  // namespace

std::vector<float> synthetic_scan(int64_t frame_index, const SyntheticEpisodeOptions& options,
                                  std::mt19937_64& rng) {
  constexpr double kPi = std::numbers::pi;
  std::normal_distribution<double> noise(0.0, options.range_noise_m);
  const double origin[3] = {0, 0, 0};
  const int n = options.rays_per_frame;
  std::vector<float> xyz(static_cast<size_t>(n) * 3, 0.0f);
  // Rosette-like pattern: the phase advances every frame, so frames sample new directions.
  const double phase = 0.6180339887 * static_cast<double>(frame_index);
  for (int i = 0; i < n; ++i) {
    const double s = (i + phase) / n;
    const double az = 2 * kPi * std::fmod(s * 37.0 + phase, 1.0) - kPi;
    // MID-360 elevation -7..52 deg in its own frame; mounted upside down, that is 52 deg below to
    // 7 deg above the horizon here (directions in the upright frame at the sensor).
    const double el_deg = -52.0 + 59.0 * (0.5 + 0.5 * std::sin(2 * kPi * (s * 1.0e3 + phase)));
    const double el = el_deg * kPi / 180.0;
    const double d[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    double t = INFINITY;
    if (d[2] < -1e-6) t = (kFloorZ - origin[2]) / d[2];
    t = std::min(t, hit_box(origin, d, kTable));
    for (const Box& b : kBoxes) t = std::min(t, hit_box(origin, d, b));
    for (const Sphere& c : kCups) t = std::min(t, hit_sphere(origin, d, c));
    if (!std::isfinite(t) || t > 40.0) continue;  // no return: a zero point
    const double range = t + noise(rng);
    if (range <= 0) continue;
    // In the sensor's own frame: mounted inverted, it is the upright frame turned π about x.
    const double own[3] = {d[0], -d[1], -d[2]};
    for (int k = 0; k < 3; ++k)
      xyz[3 * static_cast<size_t>(i) + k] = static_cast<float>(range * own[k]);
  }
  return xyz;
}

SyntheticFrame synthetic_frame(int64_t frame_index, const SyntheticEpisodeOptions& options,
                               std::mt19937_64& rng) {
  const std::vector<float> scan = synthetic_scan(frame_index, options, rng);
  lidar::PrepareOptions po;
  po.crop_radius_m = options.crop_radius_m;
  po.points_per_frame = options.points_per_frame;
  lidar::PreparedFrame prepared = lidar::prepare_frame(scan, po, rng);
  SyntheticFrame out;
  out.xyz = std::move(prepared.xyz);
  out.num_raw_points = prepared.num_raw_points;
  out.num_cropped_points = prepared.num_cropped_points;
  return out;
}

JointVector synthetic_joint_positions(double t_s) {
  // Around the middle of each joint's URDF range, so every value is a pose the G1 can take.
  const auto& joints = robot::RobotModel::g1().joints();
  JointVector q{};
  for (int j = 0; j < kNumJoints; ++j) {
    const double mid = 0.5 * (joints[j].lower + joints[j].upper);
    const double half = 0.5 * (joints[j].upper - joints[j].lower);
    const double amplitude =
        std::min(j < 15 ? 0.05 : 0.3, 0.8 * half);  // legs and waist barely move
    q[j] = (j < 29 ? 0.0 : mid) + amplitude * std::sin(0.5 * t_s + 0.37 * j);
    q[j] = std::clamp(q[j], joints[j].lower, joints[j].upper);
  }
  return q;
}

void write_synthetic_episode(EpisodeWriter& writer, const SyntheticEpisodeOptions& options,
                             const std::function<void(int64_t, int64_t)>& progress) {
  std::mt19937_64 rng(options.seed);
  const auto period = [](double hz) { return static_cast<int64_t>(std::llround(1e9 / hz)); };
  const int64_t end_ns = options.start_time_ns + static_cast<int64_t>(options.duration_s * 1e9);
  const int64_t frame_dt = period(options.frame_rate_hz);
  const int64_t proprio_dt = period(options.proprio_rate_hz);
  const bool with_commands = options.command_rate_hz > 0;
  const int64_t command_dt = with_commands ? period(options.command_rate_hz) : INT64_MAX;
  const int64_t total_frames = (end_ns - options.start_time_ns + frame_dt - 1) / frame_dt;
  // Commands start 1 s in, so the "before the first command" rule is exercised.
  int64_t next_frame = options.start_time_ns + frame_dt / 2;
  int64_t next_proprio = options.start_time_ns;
  int64_t next_command = with_commands ? options.start_time_ns + 1'000'000'000 : INT64_MAX;
  int64_t frame_index = 0;
  while (true) {
    const int64_t t = std::min({next_frame, next_proprio, next_command});
    if (t >= end_ns) break;
    const double t_s = static_cast<double>(t - options.start_time_ns) * 1e-9;
    if (t == next_proprio) {
      ProprioSample s;
      s.t_ns = t;
      s.q = synthetic_joint_positions(t_s);
      const JointVector ahead = synthetic_joint_positions(t_s + 1e-3);
      for (int j = 0; j < kNumJoints; ++j) {
        s.dq[j] = (ahead[j] - s.q[j]) / 1e-3;
        s.tau[j] = -2.0 * s.q[j];
      }
      s.imu_acc = {0.0, 0.0, 9.81};
      writer.append(s);
      next_proprio += proprio_dt;
    } else if (t == next_command) {
      const JointVector target = synthetic_joint_positions(t_s + 0.05);
      CommandSample c;
      c.t_ns = t;
      std::copy(target.begin() + kFirstActionJoint, target.end(), c.q_target.begin());
      for (int j = kFirstActionJoint; j < dataset::kNumJoints;
           ++j) {  // the arms and hands are told
        c.q_target_all[j] = target[j];
        c.set_mask[j] = 1;
      }
      c.loco = {0.2 * std::sin(0.2 * t_s), 0.0, 0.1 * std::cos(0.3 * t_s), 0.75};
      writer.append(c);
      TeleopSample tp;
      tp.t_ns = t;
      tp.head_pose = {0.0, 0.0, 0.45, 1, 0, 0, 0};
      tp.left_wrist_target = {0.30, 0.20 + 0.05 * std::sin(t_s), 0.10, 1, 0, 0, 0};
      tp.right_wrist_target = {0.30, -0.20 - 0.05 * std::sin(t_s), 0.10, 1, 0, 0, 0};
      std::copy(target.begin() + kFirstActionJoint, target.begin() + kFirstActionJoint + kIkDim,
                tp.ik_solution.begin());
      tp.ik_ok = true;
      writer.append(tp);
      next_command += command_dt;
    } else {
      const SyntheticFrame f = synthetic_frame(frame_index, options, rng);
      LidarFrame lf;
      lf.t_ns = t;
      lf.xyz = f.xyz;
      lf.num_raw_points = f.num_raw_points;
      lf.num_cropped_points = f.num_cropped_points;
      writer.append(lf);
      ++frame_index;
      next_frame += frame_dt;
      if (progress) progress(frame_index, total_frames);
    }
  }
}

}  // namespace omnidp::sim
