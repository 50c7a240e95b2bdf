#pragma once
// What `omnidp teleop` and `omnidp demo` share: the options, the XR source, and the robot —
// the embedded simulator by default, or the one on the wire with --robot.

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "omnidp/recorder/wire_input.hpp"
#include "omnidp/session/teleop_session.hpp"
#include "omnidp/sim/embedded_sim.hpp"
#include "omnidp/xr/webxr_server.hpp"
#include "omnidp/xr/xr_trace.hpp"

namespace omnidp::app {

struct TeleopRunConfig {
  std::string xr_trace;  // bundled name or file; empty: the WebXR server
  int plays = 1;         // replay the trace this many times
  std::string listen = "127.0.0.1:8443";
  std::string cert_dir;    // empty: $XDG_CONFIG_HOME/omnidp/webxr (or ~/.config/...)
  std::string token_file;  // --token-file; neither it nor $OMNIDP_WEBXR_TOKEN: random per run
  std::string token_on_command_line;  // --token: refused (it shows in ps)
  std::string save_xr_trace;
  bool robot = false;  // true: the G1 on the wire; false: the embedded simulator
  robot::DdsOptions dds;
  std::string arm_topic = "arm_sdk";
  std::string loco_output = "unitree";
  std::filesystem::path record_dir;  // empty: do not record
  std::string task, operator_name, notes;
  std::string lidar_udp = "0.0.0.0:56301";
  bool lidar_verify_crc = false;  // --lidar-verify-crc
  std::string lidar_topic;
  std::string precision = "float32";
  bool warn_sparse_frames = true;  // false: sparse LiDAR frames counted per episode, not warned
  bool keyboard = true;
  uint64_t seed = 1;
  double ramp_s = 1.0;
  bool view = true;            // stream the operator's view to the page (--no-view: not)
  size_t view_points = 30000;  // --view-points: the full scan thinned to at most this many
  session::SessionOptions session;
  std::string sim_scene_xml;  // the embedded simulator's scene (a task's); empty: the default
  // The embedded simulator's real-time factor (0: as fast as it runs). Other than 1 the
  // simulator drives the process's clock (omnidp/clock.hpp), so the session, the XR trace and
  // the recorder run at its pace; for traces only, never a person's headset.
  double sim_speed = 1.0;
  std::shared_ptr<const xr::XrTrace> xr_trace_frames;  // a trace made here (wins over xr_trace)
  std::string xr_trace_name;                           // how to name it in the log
  /// Called about every 100 ms while the session runs, and once after it ended, with the
  /// embedded simulator's snapshot and the host time [ns] it was taken at.
  std::function<void(const sim::SimRunner::Snapshot&, int64_t t_ns)> on_sim_snapshot;
};

void add_teleop_options(CLI::App& cmd, TeleopRunConfig& cfg);
std::unique_ptr<xr::XrSource> make_xr_source(const TeleopRunConfig& cfg);
std::string source_description(const TeleopRunConfig& cfg, xr::XrSource& source);

/// The robot a command drives: the simulator in this process (default, sim::EmbeddedSim) or
/// the one on the wire (--robot: nothing to run here).
class EmbeddedRobot {
 public:
  explicit EmbeddedRobot(const TeleopRunConfig& cfg);
  ~EmbeddedRobot();
  /// The recorder for this robot: for the simulator, on a free loopback LiDAR port.
  /// `tap` (may be empty) gets each raw cloud too (the operator's view).
  std::unique_ptr<recorder::WireRecorder> make_recorder(const TeleopRunConfig& cfg,
                                                        recorder::CloudTap tap = {});
  /// The LiDAR input of the operator's view when nothing records: the simulator's packets on a
  /// free loopback port (it is told), or the robot's on --lidar-udp. PointCloud2 (--lidar-topic)
  /// comes through the session's link instead: nullptr then. Throws when the port is taken.
  std::unique_ptr<lidar::LivoxUdpSource> open_view_lidar(const TeleopRunConfig& cfg,
                                                         recorder::CloudTap tap);
  /// Where the simulator sends its Livox packets (instead of a recorder's ports).
  void set_lidar_ports(uint16_t points, uint16_t imu) {
    lidar_port_ = points;
    imu_port_ = imu;
  }
  bool simulated() const { return sim_; }
  void start_sim();
  /// Stops the simulator; returns why its thread had ended on its own (an error), if it had.
  std::optional<std::string> stop_sim();
  /// The embedded simulator's objects and time (sim::SimRunner::snapshot); nullopt when there is
  /// no simulator running here.
  std::optional<sim::SimRunner::Snapshot> sim_snapshot() const;
  robot::DdsOptions dds() const { return dds_; }
  std::string description() const;

 private:
  bool sim_ = false;
  robot::DdsOptions dds_;
  uint16_t lidar_port_ = 0, imu_port_ = 0;
  uint64_t seed_ = 1;
  double speed_ = 1.0;
  std::string scene_xml_;
  std::unique_ptr<sim::EmbeddedSim> sim_thread_;
};

/// Waits, up to 5 s of the host's clock or until `stop`, until the recorder's own link (a
/// participant of its own, discovering each writer by itself) hears the joint state, what
/// `sender` writes on (RobotLink::command_topics: advertise them first) and, with `hands`, both
/// hands' states. An episode started before records those joints as NaN. Each thing still
/// unheard then goes to `warn` as one phrase ("the recorder does not hear ... yet: recorded as
/// NaN until it does"); nothing when stopped (the run then ends at once).
void wait_until_recorder_hears(const recorder::WireRecorder& rec, const robot::RobotLink& sender,
                               bool hands, const std::atomic<bool>& stop,
                               const std::function<void(const std::string&)>& warn);

/// Runs one session; the saved episodes go to stdout (and *saved). Returns the exit code.
int run_teleop(const TeleopRunConfig& cfg, const std::atomic<bool>& stop,
               std::vector<std::filesystem::path>* saved, const char* prog);

}  // namespace omnidp::app
