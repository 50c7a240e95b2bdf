// omnidp run-policy: the policy closes the loop on the simulator (default) or the G1 — live
// MID-360 frames prepared by the recorder's own crop + sample, the joint state, a new action
// chunk every frame, executed through the replay safety layer.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <iostream>
#include <memory>
#include <random>

#include "commands.hpp"
#include "omnidp/inference/policy.hpp"
#include "omnidp/inference/policy_runner.hpp"
#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/replay/replay.hpp"
#include "teleop_run.hpp"

namespace omnidp::app {

namespace {

struct RunPolicyConfig {
  std::string weights;
  bool robot = false;
  robot::DdsOptions dds;
  std::string lidar_udp = "0.0.0.0:56301";
  double duration_s = 0, ramp_s = 2.0;
  double chunk_timeout_s = 0.5;  // inference::PolicyRunnerOptions
  int execute_steps = 8;
  uint64_t seed = 1;
  replay::ReplayOptions options;
};

}  // namespace

Run add_run_policy(CLI::App& app) {
  auto cfg = std::make_shared<RunPolicyConfig>();
  auto* cmd = app.add_subcommand(
      "run-policy",
      "Run a policy on the simulator (default) or the G1: live LiDAR frames and joint state in, "
      "action chunks out through the replay safety layer (ramps, limits, aborts)");
  cmd->add_option("--weights", cfg->weights, "Policy weight file")
      ->required()
      ->check(CLI::ExistingFile);
  add_robot_or_sim_options(*cmd, cfg->robot, cfg->dds);
  cmd->add_option("--lidar-udp", cfg->lidar_udp, "With --robot: [HOST:]PORT of the MID-360 packets")
      ->capture_default_str();
  cmd->add_option("--duration", cfg->duration_s, "Run this long [s] (0: until Ctrl-C)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--execute", cfg->execute_steps,
                  "Rows of each action chunk executed (10 Hz) before the next")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--chunk-timeout", cfg->chunk_timeout_s,
                  "Abort when the newest action chunk comes from a frame older than this [s] "
                  "(LiDAR frames stopped, "
                  "or the policy is too slow for this machine)")
      ->check(CLI::Range(0.1, 10.0))
      ->capture_default_str();
  cmd->add_option("--ramp", cfg->ramp_s, "Ramp in and out [s]")
      ->check(CLI::Range(0.2, 20.0))
      ->capture_default_str();
  cmd->add_option("--max-error", cfg->options.max_tracking_error_rad,
                  "Abort when an arm joint trails its target by more [rad]")
      ->capture_default_str();
  cmd->add_option("--velocity-cap", cfg->options.filter.arm_velocity_max,
                  "Arm target speed cap [rad/s]")
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed, "Sampler noise seed")->capture_default_str();
  return [cfg, cmd]() {
    if (cfg->robot) apply_robot_defaults(*cmd, cfg->dds);
    const auto policy = inference::Policy::load(cfg->weights);
    const auto& c = policy.config();
    inference::PolicyRunnerOptions ro;
    ro.duration_s = cfg->duration_s;
    ro.execute_steps = cfg->execute_steps;
    ro.chunk_timeout_s = cfg->chunk_timeout_s;
    ro.seed = cfg->seed;
    ro.replay = cfg->options;
    ro.replay.filter.ramp_up_s = ro.replay.filter.ramp_down_s = cfg->ramp_s;
    const std::atomic<bool>& stop = stop_on_signals();
    TeleopRunConfig t;
    t.robot = cfg->robot;
    t.dds = cfg->dds;
    EmbeddedRobot robot(t);

    // The link and the runner before the LiDAR source, whose receive thread feeds the runner:
    // it is destroyed first.
    robot::RobotLinkOptions lo;
    lo.dds = robot.dds();
    robot::RobotLink link(lo);
    std::unique_ptr<inference::PolicyRunner> runner;
    try {
      runner = std::make_unique<inference::PolicyRunner>(policy, link, ro);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(cfg->weights + ": " + e.what());
    }
    // LiDAR: the same crop + uniform sample as recording; the runner keeps the first `points`.
    lidar::PrepareOptions prep;
    std::mt19937_64 rng(cfg->seed);
    lidar::PreparedFrame scratch;
    lidar::LivoxUdpOptions uo;
    if (robot.simulated()) {
      uo.bind_address = "127.0.0.1";
      uo.point_port = uo.imu_port = 0;
    } else {
      parse_endpoint(cfg->lidar_udp, "--lidar-udp", uo.bind_address, uo.point_port, false, 1,
                     65435);
      uo.imu_port = static_cast<uint16_t>(uo.point_port + 100);
    }
    lidar::LivoxUdpSource lidar_source(uo, [&](lidar::HostFrame&& f) {
      lidar::prepare_frame(f.frame.points.xyz, prep, rng, scratch);
      runner->push_frame(f.t_ns, scratch.xyz);
    });
    robot.set_lidar_ports(lidar_source.point_port(), lidar_source.imu_port());
    robot.start_sim();
    std::cerr << "omnidp run-policy: " << cfg->weights << " (" << c.frames << " frames x "
              << c.points << " points, " << c.inference_steps << " DDIM steps) -> "
              << robot.description() << "\n";
    auto report = runner->run(stop);
    lidar_source.stop();
    const auto sim_error = robot.stop_sim();
    const replay::ReplayReport& r = report.replay;
    std::vector<double>& step_ms = report.step_ms;
    std::sort(step_ms.begin(), step_ms.end());
    std::printf(
        "%s: ran %.1f s, %zu policy steps (median %.1f ms), %llu commands, %llu values clamped\n",
        r.completed ? "completed" : "ABORTED", r.played_s, step_ms.size(),
        step_ms.empty() ? 0.0 : step_ms[step_ms.size() / 2],
        static_cast<unsigned long long>(r.commands_sent),
        static_cast<unsigned long long>(r.clamped));
    if (!r.completed)
      std::printf("abort: %s (the arms were held, then handed back)\n", r.abort_reason.c_str());
    if (sim_error) {
      std::fprintf(stderr, "omnidp run-policy: error: %s\n", sim_error->c_str());
      return 1;
    }
    return r.completed ? 0 : 3;
  };
}

}  // namespace omnidp::app
