#include "teleop_run.hpp"

#include <sys/stat.h>

#include <fstream>
#include <iostream>

#include "omnidp/clock.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/teleop/arm_ik.hpp"

namespace omnidp::app {

void add_teleop_options(CLI::App& cmd, TeleopRunConfig& cfg) {
  cmd.add_option(
      "--xr-trace", cfg.xr_trace,
      "Replay an XR trace instead of serving WebXR: a file, or the bundled 'pick-and-place'");
  cmd.add_option("--plays", cfg.plays, "Replay the trace this many times")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd.add_option(
         "--listen", cfg.listen,
         "HOST:PORT of the WebXR page (HTTPS); 0.0.0.0:8443 to let the headset in over Wi-Fi")
      ->capture_default_str();
  cmd.add_option("--cert-dir", cfg.cert_dir,
                 "Where the self-signed TLS certificate lives (made on first run); default "
                 "~/.config/omnidp/webxr");
  cmd.add_option("--token-file", cfg.token_file,
                 "Read the session token the URL needs from this file (>= 128 bits; default: "
                 "random per run, or "
                 "$OMNIDP_WEBXR_TOKEN)");
  // On the command line a token shows in ps to every user of the machine: refused, with the way
  // out.
  cmd.add_option("--token", cfg.token_on_command_line)->group("");
  cmd.add_option("--save-xr-trace", cfg.save_xr_trace, "Save the XR session to this trace file");
  add_robot_or_sim_options(cmd, cfg.robot, cfg.dds);
  cmd.add_option(
         "--arm-topic", cfg.arm_topic,
         "arm_sdk: blend with the locomotion controller (weight ramps); lowcmd: low-level mode")
      ->check(CLI::IsMember({"arm_sdk", "lowcmd"}))
      ->capture_default_str();
  cmd.add_option("--loco-output", cfg.loco_output,
                 "unitree: walk through the G1's own locomotion service (rt/api/sport, "
                 "unitree_sdk2's LocoClient); "
                 "topic: rt/omnidp/loco_cmd for a lower-body policy of your own (docs/dds.md)")
      ->check(CLI::IsMember({"unitree", "topic"}))
      ->capture_default_str();
  cmd.add_option("--rate", cfg.session.rate_hz,
                 "The clock's control rate [Hz]: steps when no XR frame comes (a step runs as "
                 "each XR frame arrives)")
      ->check(CLI::Range(10.0, 1000.0))
      ->capture_default_str();
  cmd.add_option("--ipopt-linear-solver", cfg.session.teleop.ik.linear_solver,
                 "The IK's linear solver inside Ipopt: mumps (Debian's), or an HSL one (ma27, "
                 "ma57, ...) that Ipopt loads from libhsl.so on the library path")
      ->check(CLI::IsMember(teleop::kIpoptLinearSolvers))
      ->capture_default_str();
  cmd.add_flag("!--step-on-clock-only", cfg.session.step_on_xr_frame,
               "Step at --rate only, an XR frame waiting for the next tick (the old loop; "
               "8-9 ms more latency)");
  cmd.add_flag_callback(
      "--start-as-measured", [&cfg] { cfg.session.teleop.ready_pose.reset(); },
      "Take the arms over where they are, not ramping them to the ready pose first "
      "(docs/teleop.md)");
  cmd.add_option("--ramp", cfg.ramp_s, "Blend-weight ramp up on start and down on stop [s]")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd.add_option("--record", cfg.record_dir, "Record episodes into this dataset directory");
  cmd.add_option("--task", cfg.task, "Task description stored in each episode");
  cmd.add_option("--operator", cfg.operator_name, "Operator stored in each episode");
  cmd.add_option("--notes", cfg.notes, "Notes stored in each episode");
  cmd.add_flag("--auto-start", cfg.session.auto_start,
               "Start an episode as soon as the robot is driven");
  cmd.add_option("--episode-duration", cfg.session.episode_duration_s,
                 "Save each episode after this long [s] (0: by button/key only)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd.add_option("--success", cfg.session.episode_duration_success,
                 "Label of episodes saved by --episode-duration: 1, 0 or -1 (none)")
      ->check(CLI::Range(-1, 1))
      ->capture_default_str();
  cmd.add_option("--episodes", cfg.session.max_episodes,
                 "End the session after this many saved episodes (0: no limit)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd.add_option("--lidar-udp", cfg.lidar_udp, "With --robot: [HOST:]PORT of the MID-360 packets")
      ->capture_default_str();
  cmd.add_flag("--lidar-verify-crc", cfg.lidar_verify_crc,
               "With --robot: check each Livox packet's CRC-32 and reject mismatches (off by "
               "default, as in Livox's SDK)");
  cmd.add_option("--lidar-topic", cfg.lidar_topic,
                 "With --robot: take LiDAR frames from this PointCloud2 topic");
  cmd.add_option("--lidar-precision", cfg.precision, "float32 (lossless) or mm (scale-offset)")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  cmd.add_option("--seed", cfg.seed, "Random seed (simulator noise, downsampling)")
      ->capture_default_str();
  cmd.add_flag("!--no-keyboard", cfg.keyboard, "Do not read episode keys from the terminal");
  cmd.add_flag("!--no-view", cfg.view,
               "Do not stream the robot's view (LiDAR cloud, wrists, HUD) to the WebXR page");
  cmd.add_option("--view-points", cfg.view_points,
                 "The page's full LiDAR scan: at most this many points per frame (every k-th)")
      ->check(CLI::Range(1000, 200000))
      ->capture_default_str();
}

// The WebXR session token: --token-file, else $OMNIDP_WEBXR_TOKEN, else "" (a random one).
std::string session_token(const TeleopRunConfig& cfg) {
  if (!cfg.token_on_command_line.empty())
    throw std::invalid_argument(
        "--token: a token on the command line shows in ps to every user; put it in a file "
        "(--token-file FILE, mode 600) or in $OMNIDP_WEBXR_TOKEN");
  std::string token;
  if (!cfg.token_file.empty()) {
    std::ifstream f(cfg.token_file);
    if (!f) throw std::runtime_error(cfg.token_file + ": cannot read the token file");
    std::getline(f, token);
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back())))
      token.pop_back();
    if (token.empty()) throw std::runtime_error(cfg.token_file + ": the token file is empty");
    struct stat st {};
    if (::stat(cfg.token_file.c_str(), &st) == 0 && (st.st_mode & 077))
      std::cerr << "omnidp teleop: warning: " << cfg.token_file
                << " is readable by others (chmod 600 it)\n";
  } else if (const char* env = std::getenv("OMNIDP_WEBXR_TOKEN"); env && *env) {
    token = env;
  } else {
    return "";
  }
  try {
    xr::check_token(token);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(
        std::string(cfg.token_file.empty() ? "$OMNIDP_WEBXR_TOKEN" : cfg.token_file) + ": " +
        e.what());
  }
  return token;
}

std::unique_ptr<xr::XrSource> make_xr_source(const TeleopRunConfig& cfg) {
  if (cfg.xr_trace_frames)
    return std::make_unique<xr::XrTracePlayer>(*cfg.xr_trace_frames, omnidp::host_time_ns(),
                                               cfg.plays);
  if (!cfg.xr_trace.empty())
    return std::make_unique<xr::XrTracePlayer>(xr::load_xr_trace(cfg.xr_trace),
                                               omnidp::host_time_ns(), cfg.plays);
  if (cfg.sim_speed != 1.0)
    throw std::invalid_argument(
        "a simulator faster or slower than real time takes XR traces only, not a headset");
  xr::WebXrServerOptions wo;
  parse_endpoint(cfg.listen, "--listen", wo.host, wo.port, true, 0);
  if (!cfg.cert_dir.empty()) wo.cert_dir = cfg.cert_dir;
  wo.token = session_token(cfg);
  auto server = std::make_unique<xr::WebXrServer>(wo);
  if (!server->certificate().note.empty())
    std::cerr << "omnidp teleop: " << server->certificate().note << "\n";
  std::cerr << "omnidp teleop: open " << server->url()
            << " in the Quest browser (accept the certificate warning once), then Enter VR\n";
  if (wo.host == "127.0.0.1")
    std::cerr << "omnidp teleop: (loopback only: for a headset on Wi-Fi use --listen 0.0.0.0:"
              << server->port() << ", or adb reverse tcp:" << server->port()
              << " tcp:" << server->port() << " over USB)\n";
  return server;
}

std::string source_description(const TeleopRunConfig& cfg, xr::XrSource& source) {
  if (cfg.xr_trace_frames) return "XR trace " + cfg.xr_trace_name;
  if (!cfg.xr_trace.empty())
    return "XR trace " + cfg.xr_trace + (cfg.plays > 1 ? " x" + std::to_string(cfg.plays) : "");
  if (auto* server = dynamic_cast<xr::WebXrServer*>(&source))
    return "WebXR on " + cfg.listen.substr(0, cfg.listen.rfind(':')) + ":" +
           std::to_string(server->port());
  return "XR";
}

EmbeddedRobot::EmbeddedRobot(const TeleopRunConfig& cfg)
    : sim_(!cfg.robot),
      dds_(cfg.dds),
      seed_(cfg.seed),
      speed_(cfg.sim_speed),
      scene_xml_(cfg.sim_scene_xml) {}

EmbeddedRobot::~EmbeddedRobot() {
  if (sim_thread_) sim_thread_->stop();
}

std::string EmbeddedRobot::description() const {
  return sim_ ? "embedded simulator (DDS domain " + std::to_string(dds_.domain_id) + ")"
              : "robot on DDS domain " + std::to_string(dds_.domain_id) +
                    (dds_.iface.empty() ? std::string() : " via " + dds_.iface);
}

namespace {
// The Livox input's address for this robot: the simulator on a free loopback port, the robot's
// on --lidar-udp.
lidar::LivoxUdpOptions livox_options(const TeleopRunConfig& cfg, bool sim) {
  lidar::LivoxUdpOptions udp;
  if (sim) {
    udp.bind_address = "127.0.0.1";
    udp.point_port = 0;  // any free port: the simulator is told which
    udp.imu_port = 0;
  } else {
    parse_endpoint(cfg.lidar_udp, "--lidar-udp", udp.bind_address, udp.point_port, false, 1, 65435);
    udp.decoder.verify_crc = cfg.lidar_verify_crc;
    udp.imu_port = static_cast<uint16_t>(udp.point_port + 100);
  }
  return udp;
}
}  // namespace

std::unique_ptr<lidar::LivoxUdpSource> EmbeddedRobot::open_view_lidar(const TeleopRunConfig& cfg,
                                                                      recorder::CloudTap tap) {
  if (!sim_ && !cfg.lidar_topic.empty()) return nullptr;
  auto udp = std::make_unique<lidar::LivoxUdpSource>(
      livox_options(cfg, sim_),
      [tap = std::move(tap)](lidar::HostFrame&& f) { tap(f.t_ns, f.frame.points.xyz); });
  lidar_port_ = udp->point_port();
  imu_port_ = udp->imu_port();
  return udp;
}

std::unique_ptr<recorder::WireRecorder> EmbeddedRobot::make_recorder(const TeleopRunConfig& cfg,
                                                                     recorder::CloudTap tap) {
  recorder::WireRecorderOptions ro;
  ro.cloud_tap = std::move(tap);
  ro.out_dir = cfg.record_dir;
  ro.dds = dds_;
  ro.writer.sim = sim_;
  ro.writer.task = cfg.task;
  ro.writer.operator_name = cfg.operator_name;
  ro.writer.notes = cfg.notes;
  if (cfg.precision == "mm") ro.writer.lidar_precision = dataset::LidarPrecision::kMillimetre;
  ro.seed = cfg.seed;
  ro.warn_sparse_frames = cfg.warn_sparse_frames;
  if (!sim_ && !cfg.lidar_topic.empty()) {
    ro.lidar_input = recorder::LidarInput::kPointCloud2;
    ro.pointcloud2_topic = cfg.lidar_topic;
  } else {
    ro.udp = livox_options(cfg, sim_);
  }
  auto rec = std::make_unique<recorder::WireRecorder>(ro);
  lidar_port_ = rec->lidar_port();
  imu_port_ = rec->imu_port();
  return rec;
}

void EmbeddedRobot::start_sim() {
  if (!sim_ || sim_thread_) return;
  sim::SimOptions so;
  so.dds = dds_;
  so.seed = seed_;
  so.world.scene_xml = scene_xml_;
  so.speed = speed_;
  so.drive_process_clock = speed_ != 1.0;
  if (lidar_port_ != 0) {
    so.lidar_port = lidar_port_;
    so.imu_port = imu_port_;
  } else {
    so.lidar_udp = false;  // nobody records: no packets
  }
  sim_thread_ = std::make_unique<sim::EmbeddedSim>(so);
}

std::optional<sim::SimRunner::Snapshot> EmbeddedRobot::sim_snapshot() const {
  if (!sim_thread_) return std::nullopt;
  return sim_thread_->runner().snapshot();
}

std::optional<std::string> EmbeddedRobot::stop_sim() {
  if (!sim_thread_) return std::nullopt;
  sim_thread_->stop();
  auto error = sim_thread_->error();
  sim_thread_.reset();
  if (error) *error = "the embedded simulator stopped on an error: " + *error;
  return error;
}

void wait_until_recorder_hears(const recorder::WireRecorder& rec, const robot::RobotLink& sender,
                               bool hands, const std::atomic<bool>& stop,
                               const std::function<void(const std::string&)>& warn) {
  const auto unheard = rec.wait_until_heard(sender.command_topics(), hands, 5.0, stop);
  if (stop) return;
  for (const auto& what : unheard)
    warn("the recorder does not hear " + what + " yet: recorded as NaN until it does");
}

}  // namespace omnidp::app
