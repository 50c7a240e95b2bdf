// omnidp eval: closed-loop success rate of a policy on a simulated task. Each trial builds the
// task's scene from its own layout seed, runs the embedded simulator, drives it with the policy
// through the run-policy safety path (replay::run_targets: ramps, limits, aborts), and judges
// the task's predicate on the simulator's object poses until success or the time limit.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <random>
#include <thread>

#include "commands.hpp"
#include "omnidp/clock.hpp"
#include "omnidp/converters/cloud_image.hpp"
#include "omnidp/dataset/sim_state.hpp"
#include "omnidp/inference/policy.hpp"
#include "omnidp/inference/policy_runner.hpp"
#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/replay/replay.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/tasks/evaluation.hpp"
#include "omnidp/sim/tasks/task.hpp"
#include "omnidp/validation/image.hpp"
#include "sim_snapshot_log.hpp"
#include "task_poses.hpp"
#include "teleop_run.hpp"

namespace omnidp::app {

namespace {

namespace fs = std::filesystem;
using sim::tasks::TrialEnd;
using sim::tasks::TrialResult;

struct EvalConfig {
  std::string task;
  int trials = 10;
  uint64_t seed = 0;  // layout seed of trial 0; trial i: seed + i
  std::string policy = "weights";
  std::string weights, episode;
  std::string replay_source = "command";
  robot::DdsOptions dds;
  double time_limit_s = 0;       // 0: the task's
  double settle_s = 2.0;         // after the policy ends: the scene's last chance to succeed [s]
  double success_hold_s = 2.0;   // the predicate holding this long is a success [s]
  double collision_limit_n = 0;  // trunk or legs on the fixed scene [N]; 0: the robot's weight
  double ramp_s = 1.0;
  int execute_steps = 8;
  double chunk_timeout_s = 0.5;
  std::string out_dir;
  std::string record_dir;  // empty: trials are not recorded
  std::string strip = "top";
  int strip_px = 200;
  bool json = false;
  double speed = 1.0;  // the simulation's real-time factor; 0: as fast as it runs
  replay::ReplayOptions options;
};

// Frames of the robot's own LiDAR drawn small while a trial runs (first, middle, last kept for
// the picture strip).
class StripFrames {
 public:
  explicit StripFrames(const converters::CloudImageOptions& o) : options_(o) {}
  void add(int64_t t_ns, std::span<const float> xyz) {
    std::vector<uint8_t> rgb(static_cast<size_t>(options_.size_px * options_.size_px * 3));
    converters::render_cloud_image(xyz, options_, rgb);
    std::lock_guard lock(mutex_);
    frames_.push_back(std::move(rgb));
    t_ns_.push_back(t_ns);
  }
  /// First, middle and last frame side by side, each labelled with its time; nullopt when no
  /// frame came.
  std::optional<validation::Image> strip(const std::string& title) const {
    std::lock_guard lock(mutex_);
    if (frames_.empty()) return std::nullopt;
    const int px = options_.size_px, label = 18, gap = 4;
    validation::Image img(3 * px + 4 * gap, px + 2 * label + 2 * gap, {255, 255, 255});
    validation::Font font;
    font.draw(img, gap, label - 4, title, 13, {0, 0, 0});
    const size_t picks[3] = {0, frames_.size() / 2, frames_.size() - 1};
    for (int k = 0; k < 3; ++k) {
      const auto& f = frames_[picks[k]];
      const int x0 = gap + k * (px + gap), y0 = label + gap;
      for (int y = 0; y < px; ++y)
        for (int x = 0; x < px; ++x) {
          const uint8_t* p = &f[static_cast<size_t>((y * px + x) * 3)];
          img.set(x0 + x, y0 + y, {p[0], p[1], p[2]});
        }
      char text[48];
      std::snprintf(text, sizeof text, "frame %zu, +%.1f s", picks[k],
                    static_cast<double>(t_ns_[picks[k]] - t_ns_[0]) * 1e-9);
      font.draw(img, x0, y0 + px + label - 4, text, 12, {0, 0, 0});
    }
    return img;
  }

 private:
  converters::CloudImageOptions options_;
  mutable std::mutex mutex_;
  std::vector<std::vector<uint8_t>> frames_;
  std::vector<int64_t> t_ns_;  // host time of each frame
};

nlohmann::json measured(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

// Where the trunk or legs touched the fixed scene: {"robot_body", "scene_geom"}, or null when
// they never did.
nlohmann::json scene_touch_json(const std::string& robot_body, const std::string& scene_geom) {
  if (robot_body.empty()) return nullptr;
  return {{"robot_body", robot_body}, {"scene_geom", scene_geom}};
}

nlohmann::json trial_json(const TrialResult& t) {
  return {{"trial", t.index},
          {"layout_seed", t.layout_seed},
          {"success", t.success},
          {"outcome", sim::tasks::to_text(t.end)},
          {"duration_s", t.duration_s},
          {"verdict", t.verdict},
          {"policy_end", t.policy_end},
          {"object_rise_max_m", measured(t.object_rise_max_m)},
          {"base_travel_max_m", measured(t.base_travel_max_m)},
          {"base_turn_max_rad", measured(t.base_turn_max_rad)},
          {"base_turn_toward_object_max_rad", measured(t.base_turn_toward_object_max_rad)},
          {"base_height_min_m", measured(t.base_height_min_m)},
          {"body_scene_force_max_n", measured(t.body_scene_force_max_n)},
          {"arms_scene_force_max_n", measured(t.arms_scene_force_max_n)},
          {"body_scene_first_touch_s", measured(t.body_scene_first_touch_s)},
          {"body_scene_first_touch_where", scene_touch_json(t.body_scene_first_touch_robot_body,
                                                            t.body_scene_first_touch_scene_geom)},
          {"body_scene_force_max_where",
           scene_touch_json(t.body_scene_force_max_robot_body, t.body_scene_force_max_scene_geom)},
          {"sim_lag_given_up_s", measured(t.sim_lag_given_up_s)}};
}

// A trial's recorded episode, or null when it was not recorded.
nlohmann::json episode_json(const std::optional<fs::path>& episode) {
  return episode ? nlohmann::json(episode->string()) : nlohmann::json();
}

}  // namespace

Run add_eval(CLI::App& app) {
  auto cfg = std::make_shared<EvalConfig>();
  auto* cmd = app.add_subcommand(
      "eval",
      "Closed-loop success rate on a simulated task: N seeded trials of a policy (exported "
      "weights, or hold / replay) through the run-policy safety path, judged by the task's "
      "predicate (docs/sim.md \"Evaluation\")");
  cmd->add_option("--task", cfg->task, "pick-place or pour-ov (docs/sim.md \"Tasks\")")->required();
  cmd->add_option("--trials", cfg->trials, "Number of trials")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", cfg->seed,
                  "Layout seed of the first trial; trial i gets seed + i (`omnidp sim --task T "
                  "--task-seed S` shows one)")
      ->capture_default_str();
  auto* weights = cmd->add_option("--weights", cfg->weights, "Policy weight file (train.py)")
                      ->check(CLI::ExistingFile);
  auto* policy_option =
      cmd->add_option("--policy", cfg->policy,
                      "Instead of weights: hold (keep the start pose: the baseline a "
                      "policy must beat) or replay (play --episode's actions)")
          ->check(CLI::IsMember({"hold", "replay"}));
  weights->excludes(policy_option);
  cmd->add_option("--episode", cfg->episode,
                  "With --policy replay: the episode whose /action plays")
      ->check(CLI::ExistingFile);
  cmd->add_option("--replay-source", cfg->replay_source,
                  "With --policy replay: command (/raw/command, the rate it was sent at) or "
                  "action (/action, 10 Hz: what a policy trained on the episode learns)")
      ->check(CLI::IsMember({"command", "action"}))
      ->capture_default_str();
  add_dds_options(*cmd, cfg->dds);
  cmd->add_option("--time-limit", cfg->time_limit_s,
                  "Simulated seconds a trial may take (0: the task's own limit)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--settle", cfg->settle_s,
                  "After the policy ends before the limit: wait this long for the objects to come "
                  "to rest [s]")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--success-hold", cfg->success_hold_s,
                  "A trial succeeds once the predicate has held this long, or holds at its end [s]")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--collision-limit", cfg->collision_limit_n,
                  "End a trial as a collision (a failure) once the robot's trunk or legs push "
                  "the fixed scene (the table, the cup's stand) harder than this [N]; 0: the "
                  "robot's weight (its URDF's mass x 9.81 m/s^2). The simulated base is "
                  "kinematic: it would walk on through the table")
      ->check(CLI::Range(0.0, 1e12))
      ->capture_default_str();
  cmd->add_option("--ramp", cfg->ramp_s, "Ramp in and out [s]")
      ->check(CLI::Range(0.2, 20.0))
      ->capture_default_str();
  cmd->add_option("--execute", cfg->execute_steps,
                  "With --weights: rows of each action chunk executed (10 Hz) before the next")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--chunk-timeout", cfg->chunk_timeout_s,
                  "With --weights: abort a trial when the newest chunk's frame is older [s]")
      ->check(CLI::Range(0.1, 10.0))
      ->capture_default_str();
  cmd->add_option("--out", cfg->out_dir,
                  "Write report.json and a picture strip per trial (first, middle and last LiDAR "
                  "frame) here");
  cmd->add_option("--record", cfg->record_dir,
                  "Record each trial as an episode in this dataset directory, as `omnidp "
                  "generate` records a demonstration: the robot's joint states and LiDAR frames, "
                  "the safety path's commands (/action), the objects' and the pelvis' poses "
                  "(/raw/sim) and the trial's outcome (`success`): `omnidp view` plays it");
  cmd->add_option("--strip", cfg->strip, "The strip's view of each frame: top or ego-depth")
      ->check(CLI::IsMember({"top", "ego-depth"}))
      ->capture_default_str();
  cmd->add_option("--speed", cfg->speed,
                  "Real-time factor of the simulation; 0: as fast as the machine runs it. Other "
                  "than 1 the simulator drives the clock of the safety path and the policy, so a "
                  "policy's compute time counts in simulated time, scaled by the speed "
                  "(docs/sim.md \"Closed-loop evaluation\")")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_flag("--json", cfg->json, "Print the report as JSON instead of the table");
  return [cfg]() {
    const auto kind = sim::tasks::parse_task(cfg->task);
    if (cfg->weights.empty() && cfg->policy == "weights")
      throw std::invalid_argument("give --weights FILE, or --policy hold|replay");
    if (cfg->policy == "replay" && cfg->episode.empty())
      throw std::invalid_argument("--policy replay needs --episode FILE");
    if (cfg->policy != "replay" && !cfg->episode.empty())
      throw std::invalid_argument("--episode is for --policy replay");
    std::optional<inference::Policy> policy;
    if (!cfg->weights.empty()) policy.emplace(inference::Policy::load(cfg->weights));
    std::optional<replay::Timeline> timeline;
    if (cfg->policy == "replay")
      timeline = replay::load_timeline(cfg->episode, cfg->replay_source == "action"
                                                         ? replay::ReplaySource::kAction
                                                         : replay::ReplaySource::kRawCommand);
    const std::string policy_name =
        policy ? fs::path(cfg->weights).filename().string()
               : cfg->policy + (timeline ? " " + fs::path(cfg->episode).filename().string() : "");
    if (!cfg->out_dir.empty()) fs::create_directories(cfg->out_dir);
    converters::CloudImageOptions image;
    image.kind = converters::parse_cloud_image_kind(cfg->strip);
    image.size_px = cfg->strip_px;
    double collision_limit_n = cfg->collision_limit_n;
    if (collision_limit_n == 0) {
      double mass_kg = 0;
      for (const auto& l : robot::RobotModel::g1().links()) mass_kg += l.mass_kg;
      collision_limit_n = mass_kg * 9.81;
    }
    const std::atomic<bool>& stop = stop_on_signals();
    std::vector<TrialResult> results;
    std::vector<std::optional<fs::path>> episodes;  // per trial: its recording, if any

    for (int i = 0; i < cfg->trials && !stop; ++i) {
      TrialResult r;
      r.index = i;
      r.layout_seed = cfg->seed + static_cast<uint64_t>(i);
      const auto layout = sim::tasks::make_layout(kind, r.layout_seed);
      const double limit_s = cfg->time_limit_s > 0 ? cfg->time_limit_s : layout.time_limit_s;
      TeleopRunConfig t;
      t.dds = cfg->dds;
      t.seed = r.layout_seed;
      t.sim_scene_xml = sim::tasks::scene_mjcf(layout);
      t.sim_speed = cfg->speed;
      EmbeddedRobot robot(t);
      robot::RobotLinkOptions lo;
      lo.dds = robot.dds();
      robot::RobotLink link(lo);
      // Recording: the recorder discovers this link's writers before the trial's first command
      // (see the wait below).
      if (!cfg->record_dir.empty()) link.advertise_commands();
      std::unique_ptr<inference::PolicyRunner> runner;
      inference::PolicyRunnerOptions ro;
      ro.replay = cfg->options;
      ro.replay.filter.ramp_up_s = ro.replay.filter.ramp_down_s = cfg->ramp_s;
      if (policy) {
        ro.duration_s = 0;  // the trial's end stops it
        ro.execute_steps = cfg->execute_steps;
        ro.chunk_timeout_s = cfg->chunk_timeout_s;
        ro.seed = r.layout_seed;
        try {
          runner = std::make_unique<inference::PolicyRunner>(*policy, link, ro);
        } catch (const std::runtime_error& e) {
          throw std::runtime_error(cfg->weights + ": " + e.what());
        }
      }
      StripFrames strip(image);
      lidar::PrepareOptions prep;
      std::mt19937_64 rng(r.layout_seed);
      lidar::PreparedFrame scratch;
      // Each raw cloud: drawn for the strip, prepared for the policy (on the LiDAR's thread).
      auto on_cloud = [&](int64_t t_ns, std::span<const float> xyz) {
        if (!cfg->out_dir.empty()) strip.add(t_ns, xyz);
        if (runner) {
          lidar::prepare_frame(xyz, prep, rng, scratch);
          runner->push_frame(t_ns, scratch.xyz);
        }
      };
      // Recording, the recorder's LiDAR input takes the packets and hands each cloud on;
      // otherwise a LiDAR input of the trial's own.
      std::unique_ptr<recorder::WireRecorder> rec;
      std::unique_ptr<lidar::LivoxUdpSource> lidar_source;
      SimSnapshotLog snapshots;
      if (!cfg->record_dir.empty()) {
        t.record_dir = cfg->record_dir;
        t.task = cfg->task;
        t.operator_name = "omnidp eval (" + policy_name + ")";
        t.notes = "eval trial " + std::to_string(i) + ", layout seed " +
                  std::to_string(r.layout_seed) + ", policy " + policy_name;
        // The task scenes leave fewer than 4096 points in the crop in many frames: counted in
        // the episode, not warned once a second.
        t.warn_sparse_frames = false;
        rec = robot.make_recorder(t, on_cloud);
      } else {
        lidar::LivoxUdpOptions uo;
        uo.bind_address = "127.0.0.1";
        uo.point_port = uo.imu_port = 0;
        lidar_source = std::make_unique<lidar::LivoxUdpSource>(
            uo, [&on_cloud](lidar::HostFrame&& f) { on_cloud(f.t_ns, f.frame.points.xyz); });
        robot.set_lidar_ports(lidar_source->point_port(), lidar_source->imu_port());
      }
      robot.start_sim();
      // The episode begins with the robot's first state (none came: the trial says so below),
      // once the recorder's own link also hears both hands and this link's command topics:
      // before that, the first rows of /raw/proprio held the hands as NaN.
      if (rec && rec->wait_for_robot(ro.replay.robot_wait_s)) {
        wait_until_recorder_hears(*rec, link, true, stop, [i](const std::string& w) {
          std::cerr << "omnidp eval: warning: trial " << i + 1 << ": " << w << "\n";
        });
        rec->start_episode();
      }

      // The judge: the predicate on every fresh snapshot until success, the limit or the end.
      std::atomic<bool> trial_stop{false};
      std::mutex m;
      std::condition_variable cv;
      bool policy_done = false;
      std::optional<double> policy_done_at;
      std::thread judge([&] {
        std::unique_lock lock(m);
        double last_t = -1;
        // Simulated time the predicate began to hold; NaN while it does not.
        double success_since = std::numeric_limits<double>::quiet_NaN();
        const std::string carried = sim::tasks::carried_object(layout.kind);
        double start_z = std::numeric_limits<double>::quiet_NaN();  // at the first snapshot
        std::optional<std::array<double, 4>> start_base;            // the pelvis, likewise
        for (;;) {
          lock.unlock();
          const auto snap = robot.sim_snapshot();
          lock.lock();
          if (stop) {
            r.end = TrialEnd::kStopped;
            break;
          }
          if (snap && std::isfinite(snap->sim_time_s) && snap->sim_time_s > last_t) {
            last_t = snap->sim_time_s;
            if (rec) snapshots.add(*snap, omnidp::host_time_ns());
            const auto v = sim::tasks::evaluate(layout, task_poses(snap->bodies));
            r.verdict = v.summary;
            for (const auto& b : snap->bodies)
              if (b.name == carried) {
                if (std::isnan(start_z)) start_z = b.pos[2];
                const double rise = b.pos[2] - start_z;
                if (!(rise <= r.object_rise_max_m)) r.object_rise_max_m = rise;  // NaN at first
              }
            if (std::isfinite(snap->base_pose[0])) {
              if (!start_base) start_base = snap->base_pose;
              const auto& b = snap->base_pose;
              const double travel = std::hypot(b[0] - (*start_base)[0], b[1] - (*start_base)[1]);
              const double turn =
                  std::abs(std::remainder(b[3] - (*start_base)[3], 2 * std::numbers::pi));
              const double toward = sim::tasks::turn_toward_object(layout, *start_base, b);
              // NaN at first: each comparison is then false and takes the value.
              if (!(toward <= r.base_turn_toward_object_max_rad))
                r.base_turn_toward_object_max_rad = toward;
              if (!(travel <= r.base_travel_max_m)) r.base_travel_max_m = travel;
              if (!(turn <= r.base_turn_max_rad)) r.base_turn_max_rad = turn;
              if (!(b[2] >= r.base_height_min_m)) r.base_height_min_m = b[2];
            }
            r.sim_lag_given_up_s = snap->lag_given_up_s;
            // Cumulative over every step of the trial (the snapshot keeps them).
            if (const auto& c = snap->scene_contact_max; std::isfinite(c.trunk_legs_n)) {
              r.body_scene_force_max_n = c.trunk_legs_n;
              r.arms_scene_force_max_n = c.arms_hands_n;
              r.body_scene_first_touch_s = snap->body_scene_first_touch_s;
              r.body_scene_first_touch_robot_body = snap->body_scene_first_touch.robot_body;
              r.body_scene_first_touch_scene_geom = snap->body_scene_first_touch.scene_geom;
              r.body_scene_force_max_robot_body = c.trunk_legs_hardest.robot_body;
              r.body_scene_force_max_scene_geom = c.trunk_legs_hardest.scene_geom;
              if (c.trunk_legs_n > collision_limit_n) {
                r.end = TrialEnd::kCollision;
                r.duration_s = snap->sim_time_s;
                break;
              }
            }
            r.duration_s = snap->sim_time_s;
            // Success is a state that lasts (a box carried low over the zone is not yet put
            // down): the predicate holding for success_hold_s, or holding when the trial ends.
            if (!v.success) success_since = std::numeric_limits<double>::quiet_NaN();
            if (v.success && std::isnan(success_since)) success_since = snap->sim_time_s;
            if (v.success && snap->sim_time_s - success_since >= cfg->success_hold_s) {
              r.success = true;
              r.end = TrialEnd::kSuccess;
              r.duration_s = success_since;
              break;
            }
            if (policy_done && !policy_done_at) policy_done_at = snap->sim_time_s;
            const bool at_limit = snap->sim_time_s >= limit_s;
            const bool settled =
                policy_done_at && snap->sim_time_s >= *policy_done_at + cfg->settle_s;
            if (at_limit || settled) {
              r.end = at_limit ? TrialEnd::kTimeLimit : TrialEnd::kPolicyEnd;
              if (v.success) {
                r.success = true;
                r.end = TrialEnd::kSuccess;
                r.duration_s = success_since;
              }
              break;
            }
          }
          // Snapshots come every 20 ms of simulated time: look a little more often.
          cv.wait_for(lock, std::chrono::milliseconds(10));
        }
        trial_stop = true;
      });
      replay::ReplayReport rep;
      if (runner) {
        rep = runner->run(trial_stop).replay;
      } else if (timeline) {
        rep = replay::run_replay(link, *timeline, ro.replay, trial_stop);
      } else {  // hold: the pose the robot starts in, for the whole trial
        std::optional<std::array<double, robot::kNumUpperBody>> held;
        ro.replay.send_loco = false;
        // The hands' states come at 100 Hz, after the body's first: hold once both are heard.
        const auto wait_until = std::chrono::steady_clock::now() +
                                std::chrono::duration<double>(ro.replay.robot_wait_s);
        for (;;) {
          const auto s = link.state();
          if ((s && s->left_hand_t_ns != 0 && s->right_hand_t_ns != 0) || trial_stop ||
              std::chrono::steady_clock::now() > wait_until)
            break;
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        rep = replay::run_targets(
            link,
            [&](int64_t, const robot::RobotState& s, std::array<double, robot::kNumUpperBody>& q,
                robot::LocoCommand&, std::string& why) {
              if (!held) {
                held.emplace();
                for (int j = 0; j < robot::kNumUpperBody; ++j) {
                  (*held)[j] = s.q[robot::kFirstUpperBodyJoint + j];
                  if (!std::isfinite((*held)[j])) {
                    why = "no measured position of joint " +
                          std::to_string(robot::kFirstUpperBodyJoint + j) + " to hold";
                    return replay::SourceStatus::kAbort;
                  }
                }
              }
              q = *held;
              return replay::SourceStatus::kPlay;
            },
            ro.replay, trial_stop);
      }
      {
        std::lock_guard lock(m);
        policy_done = true;
      }
      cv.notify_all();
      judge.join();
      // The episode ends with the trial, labelled by its outcome; what the simulator did is
      // added to it once it is saved.
      std::optional<fs::path> episode;
      if (rec && rec->recording()) episode = rec->stop_episode(r.success ? 1 : 0);
      if (lidar_source) lidar_source->stop();
      const auto sim_error = robot.stop_sim();
      rec.reset();
      if (sim_error) throw std::runtime_error(*sim_error);
      if (!stop && !rep.completed && rep.abort_reason.rfind("stopped before the robot", 0) == 0)
        throw std::runtime_error("trial " + std::to_string(i) + " (seed " +
                                 std::to_string(r.layout_seed) +
                                 "): the embedded simulator never answered on DDS domain " +
                                 std::to_string(cfg->dds.domain_id));
      r.policy_end = rep.completed ? "completed" : rep.abort_reason;
      if (trial_stop && r.end != TrialEnd::kPolicyEnd && !rep.completed &&
          rep.abort_reason.rfind("stopped", 0) == 0)
        r.policy_end = "ended with the trial";
      if (episode)
        dataset::write_sim_state(*episode, snapshots.sim_state(*episode, cfg->task, layout,
                                                               r.success ? 1 : 0, r.verdict));
      if (!cfg->out_dir.empty()) {
        char name[64];
        std::snprintf(name, sizeof name, "trial_%03d_seed_%llu.png", i,
                      static_cast<unsigned long long>(r.layout_seed));
        char title[160];
        std::snprintf(title, sizeof title, "%s seed %llu: %s after %.1f s", cfg->task.c_str(),
                      static_cast<unsigned long long>(r.layout_seed),
                      sim::tasks::to_text(r.end).c_str(), r.duration_s);
        if (auto img = strip.strip(title))
          validation::write_png(*img, fs::path(cfg->out_dir) / name);
      }
      // Progress on stderr whatever the report's form (--json goes to stdout).
      std::cerr << "omnidp eval: trial " << i + 1 << "/" << cfg->trials << " (seed "
                << r.layout_seed << "): " << sim::tasks::to_text(r.end) << " after " << r.duration_s
                << " s" << (episode ? ", recorded in " + episode->string() : std::string()) << "\n";
      results.push_back(std::move(r));
      episodes.push_back(std::move(episode));
    }

    const auto counts = sim::tasks::count_trials(results);
    const auto w = sim::tasks::wilson_interval(counts.successes, counts.trials);
    nlohmann::json j = {
        {"task", cfg->task},
        {"policy", policy_name},
        {"first_seed", cfg->seed},
        {"collision_limit_n", collision_limit_n},
        {"trials", counts.trials},
        {"successes", counts.successes},
        {"success_rate", counts.trials ? nlohmann::json(w.rate) : nlohmann::json()},
        {"interval_95", counts.trials ? nlohmann::json({w.low, w.high}) : nlohmann::json()},
        {"results", nlohmann::json::array()}};
    for (size_t k = 0; k < results.size(); ++k) {
      auto row = trial_json(results[k]);
      row["episode"] = episode_json(episodes[k]);
      j["results"].push_back(std::move(row));
    }
    if (!cfg->out_dir.empty()) {
      const fs::path report = fs::path(cfg->out_dir) / "report.json";
      std::ofstream f(report);
      f << j.dump(2) << "\n";
      if (!f.flush()) throw std::runtime_error(report.string() + ": cannot write");
    }
    if (cfg->json)
      std::cout << j.dump(2) << "\n";
    else
      std::cout << sim::tasks::success_table(cfg->task, policy_name, results);
    return stop ? 130 : 0;
  };
}

}  // namespace omnidp::app
