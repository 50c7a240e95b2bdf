#include <atomic>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "omnidp/validation/preview.hpp"
#include "omnidp/validation/validate.hpp"
#include "teleop_run.hpp"

namespace omnidp::app {

int print_info(const std::vector<std::string>& targets, bool json);  // cmd_info.cpp

namespace {
struct DemoConfig {
  std::string out = "demo_data";
  int episodes = 3;
  double duration_s = 10.0;
  std::string lidar_precision = "float32";
  uint64_t seed = 1;
  bool synthetic = false;
  int domain = 1;
};

int synthetic_demo(const DemoConfig& cfg, dataset::LidarPrecision precision) {
  dataset::EpisodeWriterOptions wo;
  wo.task = "demo: synthetic table scene";
  wo.operator_name = "omnidp demo";
  wo.sim = true;
  wo.lidar_precision = precision;
  sim::SyntheticEpisodeOptions so;
  so.duration_s = cfg.duration_s;
  so.seed = cfg.seed;
  wo.start_time_ns = so.start_time_ns;
  dataset::EpisodeWriter writer(cfg.out, robot::RobotModel::g1().joint_names(), wo);
  std::cerr << "omnidp demo: writing " << writer.path().string() << "\n";
  sim::write_synthetic_episode(writer, so);
  writer.set_success(1);
  return print_info({writer.finalize().string()}, false);
}
}  // namespace

Run add_demo(CLI::App& app) {
  auto cfg = std::make_shared<DemoConfig>();
  auto* cmd = app.add_subcommand(
      "demo",
      "The main job in the simulator: the bundled pick-and-place XR trace drives the "
      "simulated G1 through the teleop loop while the recorder writes one episode per "
      "play; then validates them, prints their info and writes a preview PNG of each");
  cmd->add_option("--out", cfg->out, "Dataset directory (created if missing)")
      ->capture_default_str();
  cmd->add_option("--episodes", cfg->episodes, "How many episodes (plays of the trace)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--lidar-precision", cfg->lidar_precision,
                  "float32: lossless (default); mm: HDF5 scale-offset, 1 mm steps, ~3x smaller")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed, "Random seed (LiDAR noise, sampling)")
      ->capture_default_str();
  cmd->add_option("--domain", cfg->domain, "DDS domain of the simulator")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  cmd->add_flag("--synthetic", cfg->synthetic,
                "Write one synthetic episode without simulator and DDS (fast, deterministic)");
  cmd->add_option("--duration", cfg->duration_s, "With --synthetic: episode length [s]")
      ->check(CLI::Range(0.5, 3600.0))
      ->capture_default_str();
  return [cfg]() {
    const auto precision = cfg->lidar_precision == "mm" ? dataset::LidarPrecision::kMillimetre
                                                        : dataset::LidarPrecision::kFloat32;
    if (cfg->synthetic) return synthetic_demo(*cfg, precision);
    TeleopRunConfig t;
    t.xr_trace = "pick-and-place";
    t.plays = cfg->episodes;
    t.record_dir = cfg->out;
    t.task = "pick and place: carry the box 15 cm to the left";
    t.operator_name = "omnidp demo";
    t.precision = cfg->lidar_precision;
    t.seed = cfg->seed;
    t.keyboard = false;
    t.dds.domain_id = cfg->domain;
    t.session.max_episodes = cfg->episodes;
    std::atomic<bool> stop{false};
    std::vector<std::filesystem::path> saved;
    int rc = run_teleop(t, stop, &saved, "omnidp demo");
    if (saved.empty()) throw std::runtime_error("no episode was saved");
    for (const auto& p : saved) {
      const auto report = validation::validate_episode(p);
      std::cerr << "omnidp demo: " << p.filename().string() << ": "
                << (report.ok() ? "valid" : "INVALID") << " (" << report.errors() << " errors, "
                << report.warnings() << " warnings)\n";
      for (const auto& f : report.findings)
        std::cerr << "  " << validation::to_string(f.severity) << ": " << f.line() << "\n";
      if (!report.ok()) rc = 1;
      auto png = p;
      png.replace_extension(".png");
      validation::write_png(validation::render_preview(p), png);
      std::cerr << "omnidp demo: preview " << png.string() << "\n";
    }
    const int info_rc = print_info({cfg->out}, false);
    return rc != 0 ? rc : info_rc;
  };
}

}  // namespace omnidp::app
