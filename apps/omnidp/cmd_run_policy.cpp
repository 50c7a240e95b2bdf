// omnidp run-policy: the policy closes the loop on the simulator (default) or the G1 — live
// MID-360 frames prepared by the recorder's own crop + sample, the joint state, a new action
// chunk every frame, executed through the replay safety layer.
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "commands.hpp"
#include "omnidp/clock.hpp"
#include "omnidp/inference/policy.hpp"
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
  double chunk_timeout_s = 0.5;  // abort when the newest chunk's frame is older than this
  int execute_steps = 8;         // rows of each chunk executed before the next chunk takes over
  uint64_t seed = 1;
  replay::ReplayOptions options;
};

struct Chunk {
  int64_t t_ns = 0;  // host time of the newest frame it was computed from
  inference::Matrix actions;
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
  cmd->add_flag(
      "--robot", cfg->robot,
      "The G1 on the wire instead of the embedded simulator: DDS domain 0 on the interface with a "
      "192.168.123.x address (unless --domain / --iface)");
  cmd->add_flag(
      "--sim", [cfg](int64_t) { cfg->robot = false; }, "The embedded simulator (default)");
  add_dds_options(*cmd, cfg->dds);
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
    if (c.state_dim != 43 || c.action_dim != 28)
      throw std::runtime_error(cfg->weights + ": the policy's state/action sizes are not 43/28");
    if (c.points < 1 || c.points > 4096 || c.frames < 1 || c.horizon < 1)
      throw std::runtime_error(cfg->weights +
                               ": config needs 1..4096 points, >= 1 frame and horizon >= 1");
    const std::atomic<bool>& stop = stop_on_signals();
    TeleopRunConfig t;
    t.robot = cfg->robot;
    t.dds = cfg->dds;
    EmbeddedRobot robot(t);

    // LiDAR: the same crop + uniform sample as recording, then the first `points` (a uniform sample
    // too).
    std::mutex m;
    std::condition_variable new_frame;
    std::deque<std::pair<int64_t, std::vector<float>>> window;
    uint64_t frames_seen = 0;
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
      std::vector<float> pts(scratch.xyz.begin(),
                             scratch.xyz.begin() + static_cast<long>(c.points) * 3);
      std::lock_guard lock(m);
      // A gap in the frames (LiDAR outage) starts a new window: old and new frames are not a
      // sequence.
      if (!window.empty() && f.t_ns - window.back().first > 300'000'000) window.clear();
      window.emplace_back(f.t_ns, std::move(pts));
      while (window.size() > static_cast<size_t>(c.frames)) window.pop_front();
      ++frames_seen;
      new_frame.notify_one();
    });
    robot.set_lidar_ports(lidar_source.point_port(), lidar_source.imu_port());
    robot.start_sim();
    robot::RobotLinkOptions lo;
    lo.dds = robot.dds();
    robot::RobotLink link(lo);

    // The policy thread: a new chunk for every new frame, from the latest window and state.
    std::shared_ptr<const Chunk> chunk;
    std::atomic<bool> done{false};
    std::vector<double> step_ms;
    std::string fault;  // set by the policy thread (under m): the control loop aborts
    std::thread policy_thread([&] {
      try {
        std::normal_distribution<float> n01;
        std::mt19937_64 noise_rng(cfg->seed);
        uint64_t used = 0;
        inference::Matrix points(static_cast<Eigen::Index>(c.frames) * c.points, 3),
            noise(c.horizon, c.action_dim);
        std::vector<float> state(43);
        while (!done) {
          int64_t t_frame;
          {
            std::unique_lock lock(m);
            new_frame.wait_for(lock, std::chrono::milliseconds(100),
                               [&] { return done || frames_seen > used; });
            if (done || frames_seen == used) continue;
            used = frames_seen;
            if (window.size() < static_cast<size_t>(c.frames)) continue;
            for (size_t f = 0; f < window.size(); ++f)
              std::copy(window[f].second.begin(), window[f].second.end(),
                        points.data() + f * c.points * 3);
            t_frame = window.back().first;
          }
          const auto s = link.state();
          if (!s) continue;
          for (int j = 0; j < 43; ++j) state[j] = static_cast<float>(s->q[j]);
          for (Eigen::Index i = 0; i < noise.size(); ++i) noise.data()[i] = n01(noise_rng);
          const auto t0 = std::chrono::steady_clock::now();
          auto next = std::make_shared<Chunk>(Chunk{t_frame, policy.sample(points, state, noise)});
          const double ms =
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                  .count();
          std::lock_guard lock(m);
          if (!next->actions.allFinite()) {
            fault = "the policy produced non-finite actions";
            return;
          }
          step_ms.push_back(ms);
          chunk = std::move(next);
        }
      } catch (const std::exception& e) {
        std::lock_guard lock(m);
        fault = std::string("policy step failed: ") + e.what();
      }
    });
    std::cerr << "omnidp run-policy: " << cfg->weights << " (" << c.frames << " frames x "
              << c.points << " points, " << c.inference_steps << " DDIM steps) -> "
              << robot.description() << "\n";
    replay::ReplayOptions o = cfg->options;
    o.filter.ramp_up_s = o.filter.ramp_down_s = cfg->ramp_s;
    const int64_t duration_ns = static_cast<int64_t>(cfg->duration_s * 1e9);
    const int64_t frame_ns = 100'000'000;  // chunk rows are at the LiDAR rate
    replay::ReplayReport r;
    std::optional<std::array<double, robot::kNumUpperBody>> hold_pose;
    std::shared_ptr<const Chunk> current_chunk, previous_chunk;
    int64_t switch_ns = 0;
    try {
      r = replay::run_targets(
          link,
          [&](int64_t play_ns, const robot::RobotState& s,
              std::array<double, robot::kNumUpperBody>& q, robot::LocoCommand& loco,
              std::string& why) {
            if (duration_ns > 0 && play_ns > duration_ns) return replay::SourceStatus::kFinished;
            loco = {0, 0, 0, 0.74};
            std::shared_ptr<const Chunk> ch;
            {
              std::lock_guard lock(m);
              ch = chunk;
              if (!fault.empty()) {
                why = fault;
                return replay::SourceStatus::kAbort;
              }
            }
            if (!ch) {  // no chunk yet: hold the pose the arms had when we took over (once, not
                        // re-read)
              if (!hold_pose) {
                hold_pose.emplace();
                for (int i = 0; i < robot::kNumUpperBody; ++i)
                  (*hold_pose)[i] = s.q[robot::kFirstUpperBodyJoint + i];
              }
              q = *hold_pose;
              if (play_ns > 5'000'000'000) {
                why = "no action chunk within 5 s: are LiDAR frames arriving? (check --lidar-udp)";
                return replay::SourceStatus::kAbort;
              }
              return replay::SourceStatus::kPlay;
            }
            if (omnidp::host_time_ns() - ch->t_ns >
                static_cast<int64_t>(cfg->chunk_timeout_s * 1e9)) {
              char limit[32];
              std::snprintf(limit, sizeof limit, "%g", cfg->chunk_timeout_s);
              why = std::string("no new action chunk for ") + limit +
                    " s (LiDAR frames stopped or the policy is too slow: --chunk-timeout)";
              return replay::SourceStatus::kAbort;
            }
            const int64_t now = omnidp::host_time_ns();
            // Target of a chunk at `now`: its rows are 10 Hz from its frame time, linear between.
            auto target_of = [&](const Chunk& k, int i) {
              const double h =
                  std::clamp((now - k.t_ns) / static_cast<double>(frame_ns), 0.0,
                             static_cast<double>(std::min(cfg->execute_steps, c.horizon) - 1));
              const int h0 = static_cast<int>(h), h1 = std::min(h0 + 1, c.horizon - 1);
              const double w = h - h0;
              return (1 - w) * k.actions(h0, i) + w * k.actions(h1, i);
            };
            if (ch != current_chunk) {  // a new chunk: cross-fade from the old one over 0.2 s
              previous_chunk = current_chunk;
              current_chunk = ch;
              switch_ns = now;
            }
            const double fade = previous_chunk ? std::min(1.0, (now - switch_ns) / 200e6) : 1.0;
            for (int i = 0; i < robot::kNumUpperBody; ++i)
              q[i] = fade >= 1.0
                         ? target_of(*ch, i)
                         : (1 - fade) * target_of(*previous_chunk, i) + fade * target_of(*ch, i);
            return replay::SourceStatus::kPlay;
          },
          o, stop);
    } catch (...) {
      done = true;
      policy_thread.join();
      throw;
    }
    done = true;
    new_frame.notify_all();
    policy_thread.join();
    robot.stop_sim();
    std::sort(step_ms.begin(), step_ms.end());
    std::printf(
        "%s: ran %.1f s, %zu policy steps (median %.1f ms), %llu commands, %llu values clamped\n",
        r.completed ? "completed" : "ABORTED", r.played_s, step_ms.size(),
        step_ms.empty() ? 0.0 : step_ms[step_ms.size() / 2],
        static_cast<unsigned long long>(r.commands_sent),
        static_cast<unsigned long long>(r.clamped));
    if (!r.completed)
      std::printf("abort: %s (the arms were held, then handed back)\n", r.abort_reason.c_str());
    return r.completed ? 0 : 3;
  };
}

}  // namespace omnidp::app
