#include "omnidp/sim/sim_runner.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/lidar/livox_packet.hpp"
#include "omnidp/robot/robot_state.hpp"

namespace omnidp::sim {

using Clock = std::chrono::steady_clock;
constexpr int kFirstArmSdkJoint = 12;  // waist yaw: rt/arm_sdk covers the waist and both arms

void SimOptions::validate() const {
  world.validate();
  dds.validate();
  if (!(speed >= 0)) throw std::invalid_argument("speed must be >= 0");
  if (!(max_lag_s > 0) || !std::isfinite(max_lag_s))
    throw std::invalid_argument("max_lag_s must be finite and > 0");
  if (!(duration_s >= 0)) throw std::invalid_argument("duration_s must be >= 0");
  if (!(command_timeout_s > 0)) throw std::invalid_argument("command_timeout_s must be > 0");
  if (!(controller_kp >= 0 && controller_kd >= 0))
    throw std::invalid_argument("controller gains must be >= 0");
  for (double q : controller_pose)
    if (!std::isfinite(q)) throw std::invalid_argument("controller_pose must be finite");
  loco.validate();
  if (!(height_rate_m_s > 0)) throw std::invalid_argument("height_rate_m_s must be > 0");
  if (!(snapshot_period_s > 0)) throw std::invalid_argument("snapshot_period_s must be > 0");
}

struct SimRunner::Impl {
  mutable std::mutex pose_mutex;  // guards latest_base_pose (read by base_pose())
  std::array<double, 4> latest_base_pose = kUnmeasuredPose;  // after the latest step
  SimRunner::Snapshot latest_snapshot;                       // also guarded by pose_mutex
  SimOptions options;
  std::unique_ptr<World> world;
  std::unique_ptr<robot::DdsWire> wire;
  int udp = -1;
  sockaddr_in point_to{}, imu_to{};
  std::mutex mutex;  // latest commands, written by DDS threads
  std::optional<std::pair<robot::LowCommand, int64_t>> lowcmd, armsdk;
  std::optional<std::pair<robot::HandCommand, int64_t>> hand[2];
  std::optional<std::pair<robot::LocoCommandMessage, int64_t>> loco;
  uint64_t commands = 0;
  uint64_t lowcmd_refused_mode_pr = 0;
  std::unique_ptr<LocoService> loco_service;
  double height_target_m = 0;     // pelvis height the base moves to
  bool service_velocity = false;  // the latest apply_commands() took a SetVelocity in force

  ~Impl() {
    wire.reset();  // no DDS callback may run once the command slots below are gone
    if (udp >= 0) ::close(udp);
  }

  template <typename T>
  static bool fresh(const std::optional<std::pair<T, int64_t>>& c, int64_t now, double timeout) {
    return c && static_cast<double>(now - c->second) * 1e-9 < timeout;
  }

  // Latest commands -> motor targets, as the robot would apply them:
  //  - rt/lowcmd (low-level mode) drives every joint whose motor has mode 1;
  //  - otherwise the robot's own controller holds the waist and arms (12..28) at
  //    controller_pose, and rt/arm_sdk is blended in by its weight w = motor_cmd[29].q, for
  //    every one of those slots whatever its mode (Unitree's arm example sends mode 0):
  //      q* = w·q_arm_sdk + (1 − w)·q_controller, the same for dq, tau, kp, kd;
  //    weight 0 hands the arms back to the controller.
  std::array<double, 3> apply_commands() {
    std::lock_guard lock(mutex);
    const int64_t now = omnidp::host_time_ns();
    const double to = options.command_timeout_s;
    const bool have_low = fresh(lowcmd, now, to), have_arm = fresh(armsdk, now, to);
    const double weight =
        have_arm
            ? std::clamp(static_cast<double>(armsdk->first.motor_cmd[robot::kArmSdkWeightSlot].q),
                         0.0, 1.0)
            : 0.0;
    for (int j = 0; j < robot::kBodyJoints; ++j) {
      MotorTarget t;
      if (have_low) {
        const robot::MotorCommand& c = lowcmd->first.motor_cmd[j];
        if (c.mode == 1) t = {c.q, c.dq, c.tau, c.kp, c.kd, true};
      } else if (j >= kFirstArmSdkJoint) {
        const double w = std::isfinite(weight) ? weight : 0.0;
        const double q0 = options.controller_pose[j - kFirstArmSdkJoint];
        t = {q0, 0, 0, options.controller_kp, options.controller_kd, true, 1.0};
        if (have_arm && w > 0) {
          const robot::MotorCommand& c = armsdk->first.motor_cmd[j];
          t.q = w * c.q + (1 - w) * q0;
          t.dq = w * c.dq;
          t.tau = w * c.tau;
          t.kp = w * c.kp + (1 - w) * options.controller_kp;
          t.kd = w * c.kd + (1 - w) * options.controller_kd;
          t.gravity_compensation = 1 - w;
        }
      }
      if (t.active != world->target(j).active || t.active) world->set_target(j, t);
    }
    for (int h = 0; h < 2; ++h) {
      const bool have = fresh(hand[h], now, to);
      for (int i = 0; i < robot::kHandJoints; ++i) {
        const int j = (h == 0 ? robot::kFirstLeftHand : robot::kFirstRightHand) + i;
        MotorTarget t;
        if (have) {
          const robot::MotorCommand& c = hand[h]->first.motor_cmd[i];
          if (((c.mode >> 4) & 0x7) == 1) t = {c.q, c.dq, c.tau, c.kp, c.kd, true};
        }
        if (t.active != world->target(j).active || t.active) world->set_target(j, t);
      }
    }
    service_velocity = false;
    if (fresh(loco, now, to)) {
      // A NaN height (none commanded) keeps the service's.
      height_target_m = std::isnan(loco->first.height)
                            ? loco_service->stand_height_m()
                            : std::clamp(loco->first.height, options.loco.stand_height_min_m,
                                         options.loco.stand_height_max_m);
      return {loco->first.vx, loco->first.vy, loco->first.dyaw};
    }
    height_target_m = loco_service->stand_height_m();
    const auto v = loco_service->velocity(now);
    service_velocity = v != std::array<double, 3>{0, 0, 0};
    return v;
  }
};

SimRunner::SimRunner(const SimOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& s = *impl_;
  s.options = options;
  s.world = std::make_unique<World>(options.world);
  s.latest_base_pose = s.world->base_pose();
  s.wire = std::make_unique<robot::DdsWire>(options.dds);
  s.loco_service = std::make_unique<LocoService>(options.loco);
  s.height_target_m = s.world->base_pose()[2];
  // The locomotion service, answered on the DDS thread that brings the request.
  s.wire->advertise_api_response(robot::topic::kSportResponse);
  s.wire->on_api_request(robot::topic::kSportRequest, [&s](const robot::ApiRequest& r, int64_t t) {
    std::optional<robot::ApiResponse> answer;
    {
      std::lock_guard lock(s.mutex);
      answer = s.loco_service->handle(r, t);
    }
    if (answer) s.wire->publish(robot::topic::kSportResponse, *answer);
  });
  auto remember_low = [&s](auto& slot) {
    return [&s, &slot](const robot::LowCommand& c, int64_t t) {
      std::lock_guard lock(s.mutex);
      slot = std::make_pair(c, t);
      ++s.commands;
    };
  };
  // rt/lowcmd with mode_pr = 1 addresses the ankles' A/B motors; the model has pitch/roll joints
  // (mode_pr 0, what rt/lowstate reports): refused whole, counted, never applied wrongly.
  s.wire->on_low_command(robot::topic::kLowCmd, [&s](const robot::LowCommand& c, int64_t t) {
    std::lock_guard lock(s.mutex);
    if (c.mode_pr != 0) {
      ++s.lowcmd_refused_mode_pr;
      return;
    }
    s.lowcmd = std::make_pair(c, t);
    ++s.commands;
  });
  s.wire->on_low_command(robot::topic::kArmSdk, remember_low(s.armsdk));
  for (int h = 0; h < 2; ++h)
    s.wire->on_hand_command(h ? robot::topic::kRightHandCmd : robot::topic::kLeftHandCmd,
                            [&s, h](const robot::HandCommand& c, int64_t t) {
                              std::lock_guard lock(s.mutex);
                              s.hand[h] = std::make_pair(c, t);
                              ++s.commands;
                            });
  s.wire->on_loco_command(robot::topic::kLocoCmd,
                          [&s](const robot::LocoCommandMessage& c, int64_t t) {
                            std::lock_guard lock(s.mutex);
                            s.loco = std::make_pair(c, t);
                            ++s.commands;
                          });
  if (options.lidar_udp) {
    s.udp = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    for (auto [addr, port] :
         {std::pair{&s.point_to, options.lidar_port}, std::pair{&s.imu_to, options.imu_port}}) {
      addr->sin_family = AF_INET;
      addr->sin_port = htons(port);
      if (inet_pton(AF_INET, options.lidar_host.c_str(), &addr->sin_addr) != 1)
        throw std::invalid_argument("lidar host '" + options.lidar_host +
                                    "' is not an IPv4 address");
    }
  }
}

SimRunner::~SimRunner() = default;
World& SimRunner::world() { return *impl_->world; }

std::array<double, 4> SimRunner::base_pose() const {
  std::lock_guard lock(impl_->pose_mutex);
  return impl_->latest_base_pose;
}

SimRunner::Snapshot SimRunner::snapshot() const {
  std::lock_guard lock(impl_->pose_mutex);
  return impl_->latest_snapshot;
}

SimStats SimRunner::run(const std::atomic<bool>& stop,
                        const std::function<void(const SimStats&)>& progress) {
  Impl& s = *impl_;
  const SimOptions& o = s.options;
  SimStats st;
  std::mt19937_64 rng(o.seed);
  const double dt = o.world.timestep_s;
  const auto wall0 = Clock::now();
  auto schedule0 = wall0;  // step k is due at schedule0 + its simulated time / speed
  // The LiDAR's clock runs on through lags given up (not where the process's clock is the
  // simulated time: that one stood still too).
  double sensor_skipped_s = 0;
  // The process's clocks follow the steps below until run() returns, however it returns.
  struct ClockDrive {
    bool on;
    explicit ClockDrive(bool drive) : on(drive) {
      if (on) omnidp::start_simulated_clock();
    }
    ~ClockDrive() {
      if (on) omnidp::stop_simulated_clock();
    }
  } clock_drive(o.drive_process_clock);
  const auto dt_ns = static_cast<int64_t>(std::llround(dt * 1e9));
  const int64_t sensor0 = omnidp::host_time_ns();  // the LiDAR's clock starts at the host's
  uint64_t next_ray = 0;
  double ray_budget = 0;
  lidar::PointBuffer pending;  // points not yet sent
  std::vector<float> cloud;    // PointCloud2 frame being collected
  uint16_t udp_cnt = 0;
  double next_imu = 0, next_progress = 1.0, next_cloud = 0.1, next_snapshot = 0;
  World::SceneContact contact_max;                                  // over every step of this run
  double first_touch_s = std::numeric_limits<double>::quiet_NaN();  // trunk or legs, first step
  World::SceneTouch first_touch;                                    // its hardest contact
  std::vector<float> rays;
  // Sends the first n pending points as one Livox packet: 96, as the MID-360 does, except where
  // the clock skips a lag given up (the points before it go out on their own).
  const auto send_points = [&](size_t n) {
    if (s.udp >= 0) {
      lidar::LivoxHeader h;
      h.data_type = static_cast<uint8_t>(lidar::LivoxDataType::kCartesianHigh);
      h.udp_cnt = udp_cnt++;
      h.timestamp_ns = pending.t_ns.front();
      h.time_interval = static_cast<uint16_t>((pending.t_ns[n - 1] - pending.t_ns[0]) / 100 + 1);
      const auto bytes = lidar::encode_livox_points(h, std::span(pending.xyz).first(n * 3),
                                                    std::span(pending.reflectivity).first(n));
      ::sendto(s.udp, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&s.point_to),
               sizeof s.point_to);
      ++st.lidar_packets;
      st.lidar_points += n;
    }
    const auto k = static_cast<std::ptrdiff_t>(n);
    pending.xyz.erase(pending.xyz.begin(), pending.xyz.begin() + 3 * k);
    pending.t_ns.erase(pending.t_ns.begin(), pending.t_ns.begin() + k);
    pending.reflectivity.erase(pending.reflectivity.begin(), pending.reflectivity.begin() + k);
  };
  // Publishes the PointCloud2 frame collected so far, stamped `stamp_ns` (sensor clock).
  const auto publish_cloud = [&](uint64_t stamp_ns) {
    robot::PointCloud2 pc;
    pc.frame_id = "livox_frame";
    pc.stamp_sec = static_cast<int32_t>(stamp_ns / 1'000'000'000);
    pc.stamp_nanosec = static_cast<uint32_t>(stamp_ns % 1'000'000'000);
    pc.width = static_cast<uint32_t>(cloud.size() / 3);
    pc.point_step = 12;
    pc.row_step = pc.width * 12;
    pc.fields = {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}};
    pc.data.resize(cloud.size() * 4);
    std::memcpy(pc.data.data(), cloud.data(), pc.data.size());
    s.wire->publish(o.pointcloud2_topic, pc);
    cloud.clear();
  };
  while (!stop && (o.duration_s <= 0 || st.sim_time_s < o.duration_s)) {
    const auto base = s.apply_commands();
    {
      const double z = s.world->base_pose()[2], step_m = o.height_rate_m_s * dt;
      if (z != s.height_target_m)
        s.world->set_base_height(z + std::clamp(s.height_target_m - z, -step_m, step_m));
    }
    s.world->step(base);
    if (clock_drive.on) omnidp::advance_simulated_clock(dt_ns);
    if (s.service_velocity) st.loco_velocity_sim_s += dt;
    ++st.steps;
    st.sim_time_s = s.world->time_s();
    {
      const World::SceneContact contact = s.world->scene_contact();
      if (contact.trunk_legs_n > contact_max.trunk_legs_n) {
        contact_max.trunk_legs_n = contact.trunk_legs_n;
        contact_max.trunk_legs_hardest = contact.trunk_legs_hardest;
      }
      contact_max.arms_hands_n = std::max(contact_max.arms_hands_n, contact.arms_hands_n);
      if (contact.trunk_legs_n > 0 && std::isnan(first_touch_s)) {
        first_touch_s = st.sim_time_s;
        first_touch = contact.trunk_legs_hardest;
      }
      std::optional<Snapshot> snap;
      if (st.sim_time_s >= next_snapshot) {
        next_snapshot = st.sim_time_s + o.snapshot_period_s;
        snap = Snapshot{st.sim_time_s,    s.world->free_bodies(), s.world->base_pose(),
                        contact_max,      first_touch_s,          first_touch,
                        st.lag_given_up_s};
      }
      std::lock_guard lock(s.pose_mutex);
      s.latest_base_pose = s.world->base_pose();
      if (snap) s.latest_snapshot = std::move(*snap);
    }
    const uint64_t sensor_ns = static_cast<uint64_t>(sensor0) +
                               static_cast<uint64_t>((st.sim_time_s + sensor_skipped_s) * 1e9);

    robot::LowState low;
    low.mode_machine = o.mode_machine;
    // The robot's clock [ms]: the process's monotonic clock when the state is sent (the host's,
    // or the simulated time where the simulation drives the clock).
    low.tick = static_cast<uint32_t>(omnidp::monotonic_ns() / 1'000'000);
    const auto q = s.world->q(), dq = s.world->dq(), tau = s.world->tau();
    for (int j = 0; j < robot::kBodyJoints; ++j) {
      auto& m = low.motor_state[j];
      m.mode = 1;
      m.q = static_cast<float>(q[j]);
      m.dq = static_cast<float>(dq[j]);
      m.tau_est = static_cast<float>(tau[j]);
    }
    // rt/lowstate carries the pelvis IMU, as the G1's does; the LiDAR's IMU is the torso's.
    std::array<double, 4> quat;
    std::array<double, 3> gyro, acc;
    s.world->pelvis_imu(quat, gyro, acc);
    for (int i = 0; i < 4; ++i) low.imu_state.quaternion[i] = static_cast<float>(quat[i]);
    for (int i = 0; i < 3; ++i) {
      low.imu_state.gyroscope[i] = static_cast<float>(gyro[i]);
      low.imu_state.accelerometer[i] = static_cast<float>(acc[i]);
    }
    s.world->imu(quat, gyro, acc);
    if (s.wire->publish(robot::topic::kLowState, low)) ++st.lowstates;
    if (st.steps % 5 == 0) {  // hands at 100 Hz
      for (int h = 0; h < 2; ++h) {
        robot::HandState hs;
        hs.motor_state.resize(robot::kHandJoints);
        for (int i = 0; i < robot::kHandJoints; ++i) {
          const int j = (h == 0 ? robot::kFirstLeftHand : robot::kFirstRightHand) + i;
          hs.motor_state[i].q = static_cast<float>(q[j]);
          hs.motor_state[i].dq = static_cast<float>(dq[j]);
          hs.motor_state[i].tau_est = static_cast<float>(tau[j]);
        }
        hs.imu_state.quaternion = {1, 0, 0, 0};
        if (s.wire->publish(h ? robot::topic::kRightHandState : robot::topic::kLeftHandState, hs))
          ++st.hand_states;
      }
    }

    // LiDAR: this step's share of the 200k points/s, sent in packets of 96.
    ray_budget += o.lidar.points_per_second * dt;
    const int n = static_cast<int>(ray_budget);
    ray_budget -= n;
    s.world->cast_rays(o.lidar, next_ray, n, rng, rays);
    next_ray += static_cast<uint64_t>(n);
    const uint64_t span_ns = static_cast<uint64_t>(dt * 1e9);
    for (int k = 0; k < n; ++k) {
      pending.xyz.insert(pending.xyz.end(), rays.begin() + 3 * k, rays.begin() + 3 * k + 3);
      pending.t_ns.push_back(sensor_ns - span_ns +
                             span_ns * static_cast<uint64_t>(k) / std::max(n, 1));
      pending.reflectivity.push_back(100);
      if (o.lidar_pointcloud2)
        cloud.insert(cloud.end(), rays.begin() + 3 * k, rays.begin() + 3 * k + 3);
    }
    while (pending.size() >= 96) send_points(96);
    if (s.udp >= 0 && st.sim_time_s >= next_imu) {  // IMU packets at 200 Hz
      next_imu += 0.005;
      lidar::LivoxImuSample imu;
      imu.t_ns = sensor_ns;
      // The sensor is upside down: it sees gravity negated in its y and z.
      for (int i = 0; i < 3; ++i) imu.gyro[i] = static_cast<float>(gyro[i] * (i == 0 ? 1 : -1));
      for (int i = 0; i < 3; ++i)
        imu.acc[i] = static_cast<float>(acc[i] / 9.81 * (i == 0 ? 1 : -1));
      const auto bytes = lidar::encode_livox_imu({}, imu);
      ::sendto(s.udp, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&s.imu_to),
               sizeof s.imu_to);
    }
    if (o.lidar_pointcloud2 && st.sim_time_s >= next_cloud) {  // 10 Hz PointCloud2 frames
      next_cloud += 0.1;
      publish_cloud(sensor_ns);
    }

    st.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
    if (progress && st.sim_time_s >= next_progress) {
      next_progress += 1.0;
      {
        std::lock_guard lock(s.mutex);
        st.commands = s.commands;
        st.lowcmd_refused_mode_pr = s.lowcmd_refused_mode_pr;
        st.loco = s.loco_service->stats();
      }
      st.base_pose = s.world->base_pose();
      progress(st);
    }
    if (o.speed > 0) {
      // Sleep first, then judge the lag: a stall in the sleep itself (a starved thread wakes
      // late) is seen before the next step is stamped.
      const auto due = schedule0 + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(st.sim_time_s / o.speed));
      std::this_thread::sleep_until(due);
      const auto now = Clock::now();
      const double lag_s = std::chrono::duration<double>(now - due).count() * o.speed;
      if (lag_s > o.max_lag_s) {  // too far behind to catch up: start the schedule again
        schedule0 += now - due;
        st.lag_given_up_s += lag_s;
        ++st.lag_resyncs;
        if (!clock_drive.on) {  // what was measured before the skip goes out with its stamps
          if (pending.size() > 0) send_points(pending.size());
          if (o.lidar_pointcloud2 && !cloud.empty()) publish_cloud(sensor_ns);
          sensor_skipped_s += lag_s;
        }
      }
    }
  }
  std::lock_guard lock(s.mutex);
  st.commands = s.commands;
  st.lowcmd_refused_mode_pr = s.lowcmd_refused_mode_pr;
  st.loco = s.loco_service->stats();
  st.base_pose = s.world->base_pose();
  st.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return st;
}

}  // namespace omnidp::sim
