#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/sim/tasks/task.hpp"
#include "task_poses.hpp"

namespace omnidp::app {

namespace {

struct SimConfig {
  sim::SimOptions options;
  std::string lidar_udp = "127.0.0.1:56301";
  bool no_lidar_udp = false;
  std::string scene;
  std::string task;
  uint64_t task_seed = 0;
};

}  // namespace

Run add_sim(CLI::App& app) {
  auto cfg = std::make_shared<SimConfig>();
  auto* cmd = app.add_subcommand(
      "sim", "Simulated G1 + MID-360 (MuJoCo) on the robot's own DDS topics and Livox UDP");
  add_dds_options(*cmd, cfg->options.dds);
  cmd->add_option("--lidar-udp", cfg->lidar_udp,
                  "[HOST:]PORT for Livox point packets (IMU packets go to PORT+100)")
      ->capture_default_str();
  cmd->add_flag("--no-lidar-udp", cfg->no_lidar_udp, "Do not send Livox UDP packets");
  cmd->add_flag("--pointcloud2", cfg->options.lidar_pointcloud2,
                "Also publish 10 Hz PointCloud2 frames on rt/livox/lidar");
  cmd->add_option("--speed", cfg->options.speed, "Real-time factor; 0 = as fast as possible")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_option("--max-lag", cfg->options.max_lag_s,
                  "Simulated seconds behind real time (x speed) still caught up; a longer lag "
                  "(a stall, a starved CPU) is given up and counted, never made up in a burst")
      ->check(CLI::Range(1e-3, 1e3))
      ->capture_default_str();
  cmd->add_option("--duration", cfg->options.duration_s, "Simulated seconds; 0 = until Ctrl-C")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->options.seed, "Random seed (range noise)")->capture_default_str();
  cmd->add_option(
         "--loco-fsm-id", cfg->options.loco.initial_fsm_id,
         "FSM id the locomotion service starts in (500: walking; 1: damp, as a G1 after power-on)")
      ->capture_default_str();
  cmd->add_option("--scene", cfg->scene, "Scene file (MJCF <scene> fragment); default: table scene")
      ->check(CLI::ExistingFile);
  auto* task = cmd->add_option("--task", cfg->task,
                               "A task's scene instead (docs/sim.md \"Tasks\"): pick-place (a box "
                               "into a marked zone) or pour-ov (balls from a cup beside the robot "
                               "into a bowl); its predicate is judged at the end")
                   ->check(CLI::IsMember({"pick-place", "pour-ov"}));
  cmd->add_option("--task-seed", cfg->task_seed,
                  "The task's layout (object poses, sizes, distractors)")
      ->capture_default_str()
      ->needs(task);
  task->excludes("--scene");
  return [cfg]() {
    sim::SimOptions o = cfg->options;
    o.lidar_udp = !cfg->no_lidar_udp;
    if (o.lidar_udp) {
      parse_endpoint(cfg->lidar_udp, "--lidar-udp", o.lidar_host, o.lidar_port);
      o.imu_port = static_cast<uint16_t>(o.lidar_port + 100);
    }
    o.world.scene_file = cfg->scene;
    std::optional<sim::tasks::TaskLayout> layout;
    if (!cfg->task.empty()) {
      layout = sim::tasks::make_layout(sim::tasks::parse_task(cfg->task), cfg->task_seed);
      o.world.scene_xml = sim::tasks::scene_mjcf(*layout);
      std::cerr << "omnidp sim: task " << cfg->task << ", layout seed " << cfg->task_seed
                << ", time limit " << layout->time_limit_s << " s\n";
    }
    const std::atomic<bool>& stop = stop_on_signals();
    sim::SimRunner runner(o);
    std::cerr << "omnidp sim: G1 on DDS domain " << o.dds.domain_id << " (" << o.dds.iface << ")";
    if (o.lidar_udp) std::cerr << ", MID-360 packets to " << o.lidar_host << ":" << o.lidar_port;
    std::cerr << "; Ctrl-C stops\n";
    const bool tty = stderr_is_tty();
    uint64_t refused_told = 0, lag_told = 0;
    const sim::SimStats st = runner.run(stop, [tty, &refused_told, &lag_told,
                                               max_lag_s = o.max_lag_s](const sim::SimStats& s) {
      if (s.lag_resyncs > 0 && lag_told == 0)
        std::cerr << (tty ? "\r\033[K" : "") << "omnidp sim: warning: fell more than " << max_lag_s
                  << " s behind real time (the host is slow or busy): the lag is given up, not "
                     "caught up; rt/lowstate keeps its rate\n";
      lag_told = s.lag_resyncs;
      if (s.lowcmd_refused_mode_pr > refused_told) {
        if (refused_told == 0)
          std::cerr << (tty ? "\r\033[K" : "")
                    << "omnidp sim: warning: rt/lowcmd with mode_pr = 1 (ankle A/B motors) "
                       "is refused: the simulated ankles are pitch/roll joints (mode_pr 0, as "
                       "rt/lowstate says)\n";
        refused_told = s.lowcmd_refused_mode_pr;
      }
      if (!tty) return;
      char line[200];
      std::snprintf(
          line, sizeof line,
          "\r  t %.0f s  x%.2f real time  lowstate %llu  lidar packets %llu  commands %llu  "
          "given up %.2f s ",
          s.sim_time_s, s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0,
          static_cast<unsigned long long>(s.lowstates),
          static_cast<unsigned long long>(s.lidar_packets),
          static_cast<unsigned long long>(s.commands), s.lag_given_up_s);
      std::cerr << line << std::flush;
    });
    if (tty) std::cerr << "\n";
    std::printf(
        "simulated %.2f s in %.2f s (%.2fx real time): %llu steps, %llu lowstate, %llu hand "
        "states, %llu LiDAR packets (%llu points), %llu commands\n",
        st.sim_time_s, st.wall_time_s, st.wall_time_s > 0 ? st.sim_time_s / st.wall_time_s : 0.0,
        static_cast<unsigned long long>(st.steps), static_cast<unsigned long long>(st.lowstates),
        static_cast<unsigned long long>(st.hand_states),
        static_cast<unsigned long long>(st.lidar_packets),
        static_cast<unsigned long long>(st.lidar_points),
        static_cast<unsigned long long>(st.commands));
    if (st.lag_resyncs > 0)
      std::printf(
          "fell behind real time by more than %g s %llu time%s: gave up %.3f s of simulated "
          "time (not caught up)\n",
          o.max_lag_s, static_cast<unsigned long long>(st.lag_resyncs),
          st.lag_resyncs == 1 ? "" : "s", st.lag_given_up_s);
    if (layout) {
      const auto v = sim::tasks::evaluate(*layout, task_poses(runner.world().free_bodies()));
      std::printf("task %s (seed %llu) after %.2f s: %s\n", cfg->task.c_str(),
                  static_cast<unsigned long long>(cfg->task_seed), st.sim_time_s,
                  v.summary.c_str());
    }
    if (st.lowcmd_refused_mode_pr > 0)
      std::printf(
          "refused %llu rt/lowcmd messages with mode_pr = 1 (ankle A/B motors; the simulator's "
          "ankles are pitch/roll)\n",
          static_cast<unsigned long long>(st.lowcmd_refused_mode_pr));
    if (st.loco.requests > 0)
      std::printf(
          "locomotion service (rt/api/sport): %llu requests, %llu refused, %llu velocities, %llu "
          "stand heights; pelvis ended at x %.2f m, y %.2f m, height %.3f m, yaw %.2f rad\n",
          static_cast<unsigned long long>(st.loco.requests),
          static_cast<unsigned long long>(st.loco.refused),
          static_cast<unsigned long long>(st.loco.velocities),
          static_cast<unsigned long long>(st.loco.heights), st.base_pose[0], st.base_pose[1],
          st.base_pose[2], st.base_pose[3]);
    return 0;
  };
}

}  // namespace omnidp::app
