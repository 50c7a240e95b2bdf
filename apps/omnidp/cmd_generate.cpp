// omnidp generate: demonstrations of a simulated task by the scripted expert. Each episode gets
// its own layout seed; the expert's XR frames drive the embedded simulator through the same path
// as a person's (teleop session: clutch, Ipopt IK, command filter, DDS), the recorder writes the
// episode, and the task's predicate on the simulator's objects labels it (`success`, /raw/sim).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/dataset/sim_state.hpp"
#include "omnidp/sim/tasks/evaluation.hpp"
#include "omnidp/sim/tasks/expert.hpp"
#include "omnidp/sim/tasks/task.hpp"
#include "sim_snapshot_log.hpp"
#include "task_poses.hpp"
#include "teleop_run.hpp"

namespace omnidp::app {

namespace {

struct GenerateConfig {
  std::string task;
  int episodes = 10;
  uint64_t seed = 0;
  std::filesystem::path out;
  double speed = 1.0;
  bool vary = true;
  int domain = 1;
  std::string precision = "float32";
};

}  // namespace

Run add_generate(CLI::App& app) {
  auto cfg = std::make_shared<GenerateConfig>();
  auto* cmd = app.add_subcommand(
      "generate",
      "Record demonstrations of a simulated task by a scripted expert: its XR frames drive the "
      "embedded simulator through the teleop path, the recorder writes each episode, the task's "
      "predicate labels it (docs/sim.md \"Generated demonstrations\")");
  cmd->add_option("--task", cfg->task, "pick-place or pour-ov")->required();
  cmd->add_option("--episodes", cfg->episodes, "How many episodes")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed,
                  "Layout and variation seed of the first episode; episode i gets seed + i")
      ->capture_default_str();
  cmd->add_option("--out", cfg->out, "Dataset directory (created if missing)")->required();
  cmd->add_option("--speed", cfg->speed,
                  "Real-time factor of the simulation; 0: as fast as the machine runs it. Other "
                  "than 1 the simulator drives the clock of the control loop, the expert's trace "
                  "and the recorder (docs/sim.md \"Faster than real time\")")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_flag("!--no-variation", cfg->vary,
                "The expert's nominal plan: no variation of timing, approach, grasp or tremor");
  cmd->add_option("--domain", cfg->domain, "DDS domain of the embedded simulator")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  cmd->add_option("--lidar-precision", cfg->precision, "float32 or mm")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  return [cfg]() {
    const auto kind = sim::tasks::parse_task(cfg->task);
    const std::atomic<bool>& stop = stop_on_signals();
    const auto wall0 = std::chrono::steady_clock::now();
    int successes = 0, recorded = 0;
    for (int i = 0; i < cfg->episodes && !stop; ++i) {
      const uint64_t seed = cfg->seed + static_cast<uint64_t>(i);
      const auto layout = sim::tasks::make_layout(kind, seed);
      sim::tasks::ExpertOptions eo;
      eo.seed = seed;
      eo.vary = cfg->vary;
      TeleopRunConfig t;
      eo.loco = t.session.teleop.loco;  // the map the session will apply to the expert's sticks
      // The expert's wrist plans start from the zero pose, where the robot stands (its neutral
      // targets, sim/tasks/src/expert.cpp): no ready pose to ramp to first.
      t.session.teleop.ready_pose.reset();
      const auto plan = sim::tasks::plan_expert(layout, eo);
      t.xr_trace_frames = std::make_shared<xr::XrTrace>(plan.trace);
      t.xr_trace_name =
          "of the scripted expert (" + cfg->task + ", seed " + std::to_string(seed) + ")";
      t.sim_scene_xml = sim::tasks::scene_mjcf(layout);
      t.sim_speed = cfg->speed;
      t.record_dir = cfg->out;
      t.task = cfg->task;
      t.operator_name = "omnidp generate (scripted expert)";
      t.notes = plan.steps;
      t.precision = cfg->precision;
      t.seed = seed;
      t.keyboard = false;
      t.view = false;
      // The task scenes leave fewer than 4096 points in the crop in many frames: counted in each
      // episode's "episode saved" line (and per frame in the file), not warned once a second.
      t.warn_sparse_frames = false;
      t.dds.domain_id = cfg->domain;
      t.session.max_episodes = 1;
      auto snaps = std::make_shared<SimSnapshotLog>();
      t.on_sim_snapshot = [snaps](const sim::SimRunner::Snapshot& s, int64_t ns) {
        snaps->add(s, ns);
      };
      std::vector<std::filesystem::path> saved;
      const int rc = run_teleop(t, stop, &saved, "omnidp generate");
      if (rc != 0 || saved.size() != 1)
        throw std::runtime_error("episode " + std::to_string(i) + " (seed " + std::to_string(seed) +
                                 "): the session saved " + std::to_string(saved.size()) +
                                 " episodes (exit " + std::to_string(rc) + ")");
      const auto& path = saved.front();
      const auto last = snaps->last();
      if (!last) throw std::runtime_error(path.string() + ": the simulator gave no snapshot");
      const auto v = sim::tasks::evaluate(layout, task_poses(last->bodies));
      const dataset::SimState st =
          snaps->sim_state(path, cfg->task, layout, v.success ? 1 : 0, v.summary);
      dataset::write_sim_state(path, st);
      ++recorded;
      if (st.success == 1) ++successes;
      std::cerr << "omnidp generate: " << path.filename().string() << " (seed " << seed << ", "
                << plan.arm << " hand): " << st.verdict << "\n";
      std::cout << path.string() << "\n";
    }
    const double hours =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count() / 3600.0;
    const auto w = sim::tasks::wilson_interval(successes, recorded);
    std::fprintf(
        stderr,
        "omnidp generate: %d episodes, %d successful (%.0f %%, 95 %% interval %.0f-%.0f %%), "
        "%.0f episodes per hour\n",
        recorded, successes, recorded ? 100 * w.rate : 0.0, recorded ? 100 * w.low : 0.0,
        recorded ? 100 * w.high : 0.0, hours > 0 ? recorded / hours : 0.0);
    return stop ? 130 : 0;
  };
}

}  // namespace omnidp::app
