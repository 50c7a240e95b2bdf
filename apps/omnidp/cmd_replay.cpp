#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/replay/replay.hpp"
#include "omnidp/validation/validate.hpp"
#include "teleop_run.hpp"

namespace omnidp::app {

namespace {

struct ReplayConfig {
  std::string episode;
  bool robot = false, dry_run = false, force = false, no_record = false;
  robot::DdsOptions dds;
  std::string source = "command", record_dir, arm_topic = "arm_sdk";
  double from_s = 0, to_s = 0, ramp_s = 2.0;
  replay::ReplayOptions options;
};

void dry_run(const replay::Timeline& tl, const replay::ReplayOptions& o) {
  const auto limits = robot::UpperBodyLimits::from(robot::RobotModel::g1(), o.filter);
  std::printf(
      "dry run: %zu targets over %.2f s at speed %.2f (%.2f s of wall time + %.1f s ramp in, %.1f "
      "s ramp out); "
      "nothing is sent\n",
      tl.t_ns.size(), tl.duration_ns() * 1e-9, o.speed, tl.duration_ns() * 1e-9 / o.speed,
      o.filter.ramp_up_s, o.filter.ramp_down_s);
  std::printf("%8s  %-55s %-55s %s\n", "t [s]", "left arm 15..21 [rad]", "right arm 22..28 [rad]",
              "loco vx vy dyaw h");
  int beyond = 0;
  for (size_t i = 0; i < tl.t_ns.size(); ++i)
    for (int j = 0; j < robot::kNumUpperBody; ++j)
      beyond += tl.q[i][j] < limits.lower[j] || tl.q[i][j] > limits.upper[j];
  std::array<double, robot::kNumUpperBody> q;
  robot::LocoCommand l;
  for (int64_t t = tl.t_ns.front(); t <= tl.duration_ns(); t += 500'000'000) {
    tl.at(t, q, l);
    std::printf("%8.2f  ", t * 1e-9);
    for (int j = 0; j < robot::kNumArmTargets; ++j)
      std::printf("%7.3f%s", q[j], j == 6 ? "  " : "");
    std::printf("  %5.2f %5.2f %5.2f %4.2f\n", l.vx, l.vy, l.dyaw, l.height);
  }
  std::printf("%d target values lie outside the URDF limits and would be clamped\n", beyond);
}
}  // namespace

Run add_replay(CLI::App& app) {
  auto cfg = std::make_shared<ReplayConfig>();
  auto* cmd = app.add_subcommand("replay",
                                 "Play a recorded episode back on the simulator (default) or the "
                                 "robot, safely, recording what the "
                                 "robot did; then a per-joint tracking report");
  cmd->add_option("episode", cfg->episode, "Episode file")->required()->check(CLI::ExistingFile);
  add_robot_or_sim_options(*cmd, cfg->robot, cfg->dds);
  cmd->add_option("--source", cfg->source,
                  "command: /raw/command at its own rate; action: the 10 Hz /action")
      ->check(CLI::IsMember({"command", "action"}))
      ->capture_default_str();
  cmd->add_option("--speed", cfg->options.speed, "Playback speed (episode seconds per second)")
      ->check(CLI::Range(0.05, 2.0))
      ->capture_default_str();
  cmd->add_option("--from", cfg->from_s, "Start at this episode time [s]")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--to", cfg->to_s, "Stop at this episode time [s] (0: the end)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option(
         "--ramp", cfg->ramp_s,
         "Ramp from the current pose to the first target, and the blend weight down at the end [s]")
      ->check(CLI::Range(0.2, 20.0))
      ->capture_default_str();
  cmd->add_option("--max-error", cfg->options.max_tracking_error_rad,
                  "Abort when an arm joint trails its target by more [rad]")
      ->check(CLI::Range(0.01, 3.0))
      ->capture_default_str();
  cmd->add_option("--velocity-cap", cfg->options.filter.arm_velocity_max,
                  "Arm target speed cap [rad/s]")
      ->check(CLI::Range(0.1, 10.0))
      ->capture_default_str();
  cmd->add_option("--arm-topic", cfg->arm_topic,
                  "arm_sdk (blend with the locomotion controller) or lowcmd")
      ->check(CLI::IsMember({"arm_sdk", "lowcmd"}))
      ->capture_default_str();
  cmd->add_flag(
      "--no-loco", [cfg](int64_t) { cfg->options.send_loco = false; },
      "Do not send the recorded locomotion command");
  cmd->add_option("--record", cfg->record_dir,
                  "Record the replay here (default: replays/ next to the episode)");
  cmd->add_flag("--no-record", cfg->no_record, "Do not record the replay");
  cmd->add_flag("--dry-run", cfg->dry_run, "Print what would be sent; send nothing");
  cmd->add_flag("--force", cfg->force, "Replay an episode that fails validation");
  return [cfg, cmd]() {
    if (cfg->robot) apply_robot_defaults(*cmd, cfg->dds);
    const std::filesystem::path episode = cfg->episode;
    const auto report = validation::validate_episode(episode);
    if (!report.ok()) {
      for (const auto& f : report.findings)
        if (f.severity == validation::Severity::kError)
          std::cerr << "omnidp replay: " << f.line() << "\n";
      if (!cfg->force)
        throw std::runtime_error(episode.filename().string() + " fails validation (" +
                                 std::to_string(report.errors()) +
                                 " errors): refusing to replay it (--force to replay anyway)");
      std::cerr << "omnidp replay: replaying despite validation errors (--force)\n";
    }
    const auto source =
        cfg->source == "action" ? replay::ReplaySource::kAction : replay::ReplaySource::kRawCommand;
    const auto timeline = replay::load_timeline(episode, source, cfg->from_s, cfg->to_s);
    replay::ReplayOptions o = cfg->options;
    o.filter.ramp_up_s = o.filter.ramp_down_s = cfg->ramp_s;
    if (cfg->dry_run) {
      dry_run(timeline, o);
      return 0;
    }
    const std::atomic<bool>& stop = stop_on_signals();
    TeleopRunConfig t;
    t.robot = cfg->robot;
    t.dds = cfg->dds;
    t.task = "replay of " + episode.filename().string();
    t.operator_name = "omnidp replay";
    t.notes = "source: " + cfg->source + ", speed " + std::to_string(o.speed);
    if (!cfg->no_record)
      t.record_dir = cfg->record_dir.empty() ? episode.parent_path() / "replays"
                                             : std::filesystem::path(cfg->record_dir);
    EmbeddedRobot robot(t);
    std::unique_ptr<recorder::WireRecorder> rec;
    if (!t.record_dir.empty()) rec = robot.make_recorder(t);
    robot.start_sim();
    robot::RobotLinkOptions lo;
    lo.dds = robot.dds();
    lo.arm_topic = cfg->arm_topic == "lowcmd" ? robot::ArmTopic::kLowCmd : robot::ArmTopic::kArmSdk;
    robot::RobotLink link(lo);
    // Recording: the recorder discovers this link's writers before the first command.
    if (rec) link.advertise_commands();
    std::cerr << "omnidp replay: " << episode.filename().string() << " ("
              << timeline.duration_ns() * 1e-9 << " s, " << timeline.t_ns.size()
              << " targets from /"
              << (source == replay::ReplaySource::kAction ? "action" : "raw/command") << ") -> "
              << robot.description()
              << (rec ? ", recording into " + t.record_dir.string() : std::string()) << "\n";
    if (rec && !rec->wait_for_robot(5.0))
      throw std::runtime_error("no robot state: is the robot or `omnidp sim` running?");
    if (rec) {
      // Its own link also hears the hands (the simulator always sends them) and this link's
      // command topics; before that, an episode records them as NaN.
      wait_until_recorder_hears(*rec, link, robot.simulated(), stop, [](const std::string& w) {
        std::cerr << "omnidp replay: warning: " << w << "\n";
      });
      rec->start_episode();
    }
    const auto r = replay::run_replay(link, timeline, o, stop);
    std::optional<std::filesystem::path> recorded;
    if (rec) recorded = rec->stop_episode(-1);
    const auto sim_error = robot.stop_sim();
    std::printf("%-28s %10s %10s\n", "joint", "rms [rad]", "max [rad]");
    double worst_rms = 0;
    for (const auto& j : r.joints) {
      std::printf("%-28s %10.4f %10.4f\n", j.name.c_str(), j.rms_rad, j.max_rad);
      worst_rms = std::max(worst_rms, j.rms_rad);
    }
    std::printf(
        "%s: played %.2f of %.2f s, %llu commands, %llu values clamped, worst joint RMS %.4f rad\n",
        r.completed ? "completed" : "ABORTED", r.played_s,
        timeline.duration_ns() * 1e-9 - timeline.t_ns.front() * 1e-9,
        static_cast<unsigned long long>(r.commands_sent),
        static_cast<unsigned long long>(r.clamped), worst_rms);
    if (!r.completed)
      std::printf("abort: %s (the arms were held, then handed back)\n", r.abort_reason.c_str());
    if (recorded) std::printf("recorded: %s\n", recorded->string().c_str());
    if (sim_error) {
      std::fprintf(stderr, "omnidp replay: error: %s\n", sim_error->c_str());
      return 1;
    }
    return r.completed ? 0 : 3;
  };
}

}  // namespace omnidp::app
