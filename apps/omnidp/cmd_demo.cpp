#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>
#include <thread>

#include "commands.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/recorder/recorder.hpp"
#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "omnidp/teleop/arm_ik.hpp"
#include "omnidp/teleop/hand_mapping.hpp"

namespace omnidp::app {

int print_info(const std::vector<std::string>& targets, bool json);  // cmd_info.cpp

namespace {
struct DemoConfig {
  std::string out = "demo-episodes";
  double duration_s = 10.0;
  std::string lidar_precision = "float32";
  uint64_t seed = 1;
  std::string task = "demo: trace a circle above the table";
  bool synthetic = false;
  int domain = 1;
};

// Drives the simulated arms like an operator would: the left wrist traces a circle over the
// table (Ipopt IK), the right arm holds, the left hand opens and closes.
void drive(robot::RobotLink& link, double duration_s, const std::atomic<bool>& stop) {
  const auto& model = robot::RobotModel::g1();
  const auto left = robot::ArmChain::make(model, robot::Arm::kLeft);
  teleop::ArmIk ik(left);
  const teleop::HandMapping hand(model, robot::Hand::kLeft);
  const auto start = std::chrono::steady_clock::now();
  bool seeded = false;
  Eigen::Isometry3d centre = Eigen::Isometry3d::Identity();
  for (int k = 0; !stop; ++k) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (t > duration_s) break;
    const auto s = link.state();
    if (s) {
      robot::ArmVector q;
      for (int i = 0; i < 7; ++i) q[i] = s->q[15 + i];
      if (!seeded) {  // the circle starts where the hand is
        ik.reset(q);
        robot::arm_forward(left, q, centre);
        centre.translation() += Eigen::Vector3d(0.10, 0.0, 0.05);
        seeded = true;
      }
      Eigen::Isometry3d target = centre;
      const double a = 2 * std::numbers::pi * t / 4.0;  // one turn every 4 s
      target.translation() += Eigen::Vector3d(0.0, 0.08 * std::cos(a), 0.08 * std::sin(a));
      const teleop::IkResult r = ik.solve(target);
      robot::UpperBodyCommand c;
      for (int i = 0; i < robot::kNumUpperBody; ++i) {
        c.q[i] = s->q[15 + i];
        c.kp[i] = i < 14 ? 80 : 2;
        c.kd[i] = i < 14 ? 3 : 0.1;
      }
      for (int i = 0; i < 7; ++i) c.q[i] = r.q[i];
      teleop::XrController ctrl;
      ctrl.trigger = 0.5 + 0.5 * std::sin(a);
      const auto h = hand.map(ctrl);
      for (int i = 0; i < 7; ++i) c.q[14 + i] = h[i];
      link.send(c);
    }
    std::this_thread::sleep_until(start + std::chrono::milliseconds(20) * (k + 1));
  }
}

int synthetic_demo(const DemoConfig& cfg, dataset::LidarPrecision precision) {
  dataset::EpisodeWriterOptions wo;
  wo.joint_names = robot::RobotModel::g1().joint_names();
  wo.task = "demo: synthetic table scene";
  wo.operator_name = "omnidp demo";
  wo.sim = true;
  wo.lidar_precision = precision;
  sim::SyntheticEpisodeOptions so;
  so.duration_s = cfg.duration_s;
  so.seed = cfg.seed;
  wo.start_time_ns = so.start_time_ns;
  dataset::EpisodeWriter writer(cfg.out, wo);
  std::cerr << "omnidp demo: writing " << writer.path().string() << "\n";
  sim::write_synthetic_episode(writer, so);
  writer.set_success(1);
  return print_info({writer.finalize().string()}, false);
}
}  // namespace

Run add_demo(CLI::App& app) {
  auto cfg = std::make_shared<DemoConfig>();
  auto* cmd = app.add_subcommand(
      "demo", "The main job in the simulator: the simulated G1 traces a circle with its left "
              "hand while the recorder writes the episode; then prints its info");
  cmd->add_option("--out", cfg->out, "Dataset directory (created if missing)")->capture_default_str();
  cmd->add_option("--duration", cfg->duration_s, "Episode length [s]")
      ->check(CLI::Range(0.5, 3600.0))
      ->capture_default_str();
  cmd->add_option("--lidar-precision", cfg->lidar_precision,
                  "float32: lossless (default); mm: HDF5 scale-offset, 1 mm steps, ~3x smaller")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed, "Random seed (LiDAR noise, sampling)")->capture_default_str();
  cmd->add_option("--domain", cfg->domain, "DDS domain of the simulator")->capture_default_str();
  cmd->add_flag("--synthetic", cfg->synthetic,
                "Write a synthetic episode without simulator and DDS (fast, deterministic)");
  return [cfg]() {
    const auto precision = cfg->lidar_precision == "mm" ? dataset::LidarPrecision::kMillimetre
                                                        : dataset::LidarPrecision::kFloat32;
    if (cfg->synthetic) return synthetic_demo(*cfg, precision);
    recorder::RecorderOptions ro;
    ro.out_dir = cfg->out;
    ro.dds.domain_id = cfg->domain;
    ro.udp.bind_address = "127.0.0.1";
    ro.udp.point_port = 0;  // any free port: the simulator is told which
    ro.udp.imu_port = 0;
    ro.writer.sim = true;
    ro.writer.task = cfg->task;
    ro.writer.operator_name = "omnidp demo";
    ro.writer.lidar_precision = precision;
    ro.seed = cfg->seed;
    recorder::Recorder rec(ro);
    sim::SimOptions so;
    so.dds.domain_id = cfg->domain;
    so.lidar_port = rec.lidar_port();
    so.imu_port = rec.imu_port();
    so.seed = cfg->seed;
    so.duration_s = cfg->duration_s + 1.5;
    sim::SimRunner runner(so);
    std::atomic<bool> stop{false};
    std::thread sim_thread([&] { runner.run(stop); });
    robot::RobotLinkOptions lo;
    lo.dds.domain_id = cfg->domain;
    robot::RobotLink link(lo);
    std::cerr << "omnidp demo: simulator on DDS domain " << cfg->domain << ", recording "
              << cfg->duration_s << " s into " << cfg->out << "\n";
    rec.wait_for_robot(3.0);  // discovery
    rec.start_episode();
    drive(link, cfg->duration_s, stop);
    const auto st = rec.stats();
    const auto path = rec.stop_episode(1);
    stop = true;
    sim_thread.join();
    std::cerr << "omnidp demo: " << st.frames << " frames, " << st.proprio << " proprio, "
              << st.commands << " commands, " << st.dropped << " dropped\n";
    if (!path) throw std::runtime_error("no episode was written");
    return print_info({path->string()}, false);
  };
}

}  // namespace omnidp::app
