#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"

namespace omnidp::app {

int print_info(const std::vector<std::string>& targets, bool json);  // cmd_info.cpp

namespace {
struct DemoConfig {
  std::string out = "demo-episodes";
  double duration_s = 10.0;
  std::string lidar_precision = "float32";
  uint64_t seed = 1;
  std::string task = "demo: synthetic table scene";
};
}  // namespace

Run add_demo(CLI::App& app) {
  auto cfg = std::make_shared<DemoConfig>();
  auto* cmd = app.add_subcommand(
      "demo", "Record a synthetic episode (table scene, moving arms) and print its info");
  cmd->add_option("--out", cfg->out, "Dataset directory (created if missing)")
      ->capture_default_str();
  cmd->add_option("--duration", cfg->duration_s, "Episode length [s]")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  cmd->add_option("--lidar-precision", cfg->lidar_precision,
                  "float32: lossless (default); mm: HDF5 scale-offset, 1 mm steps, ~3x smaller")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed, "Random seed of the scene noise")->capture_default_str();
  cmd->add_option("--task", cfg->task, "Task text stored in the episode")->capture_default_str();
  return [cfg]() {
    dataset::EpisodeWriterOptions wo;
    wo.joint_names = robot::RobotModel::g1().joint_names();
    wo.task = cfg->task;
    wo.operator_name = "omnidp demo";
    wo.sim = true;
    wo.lidar_precision = cfg->lidar_precision == "mm" ? dataset::LidarPrecision::kMillimetre
                                                      : dataset::LidarPrecision::kFloat32;
    sim::SyntheticEpisodeOptions so;
    so.duration_s = cfg->duration_s;
    so.seed = cfg->seed;
    wo.start_time_ns = so.start_time_ns;
    dataset::EpisodeWriter writer(cfg->out, wo);
    std::cerr << "omnidp demo: writing " << writer.path().string() << "\n";
    const bool tty = stderr_is_tty();
    sim::write_synthetic_episode(writer, so, [tty](int64_t done, int64_t total) {
      if (tty && (done % 10 == 0 || done == total))
        std::cerr << "\r  frame " << done << "/" << total << std::flush;
    });
    if (tty) std::cerr << "\n";
    writer.set_success(1);
    const auto path = writer.finalize();
    return print_info({path.string()}, false);
  };
}

}  // namespace omnidp::app
