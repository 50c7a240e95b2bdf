// omnidp teleop: drive the G1 (or the embedded simulator) from a Quest 3 or an XR trace, and
// record episodes with --record.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "omnidp/lidar/pointcloud2.hpp"
#include "omnidp/view/operator_view.hpp"
#include "teleop_run.hpp"
#include "terminal.hpp"

namespace omnidp::app {

namespace {

// Raw, non-blocking keys from the terminal for the session's lifetime.
class KeyReader {
 public:
  explicit KeyReader(session::TeleopSession& s) {
    if (::isatty(STDIN_FILENO) != 1) return;
    if (::tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~(ICANON | ECHO);
    raw.c_iflag &= ~IXON;  // Ctrl-S must not stop the terminal's output (and the printer with it)
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    ::tcsetattr(STDIN_FILENO, TCSANOW, &raw);
    active_ = true;
    thread_ = std::thread([this, &s] {
      while (!quit_) {
        pollfd p{STDIN_FILENO, POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) continue;
        char c;
        if (::read(STDIN_FILENO, &c, 1) == 1)
          if (auto cmd = session::command_for_key(c)) s.post(*cmd);
      }
    });
  }
  ~KeyReader() {
    quit_ = true;
    if (thread_.joinable()) thread_.join();
    if (active_) ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  bool active() const { return active_; }

 private:
  termios saved_{};
  bool active_ = false;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

std::string status_line(const session::SessionStatus& s, const std::optional<xr::WebXrStats>& web) {
  char line[480];
  const auto& r = s.recorder;
  const auto& l = s.latency;
  std::snprintf(
      line, sizeof line,
      "\r%-9s %s%s xr %s grip %c%c | %s %5.1f s | proprio %3.0f Hz lidar %4.1f Hz cmd %3.0f Hz "
      "drops %llu | xr age %.0f ms ik %.1f/%.1f ms pub %.2f ms loop %.0f Hz | disk %s ",
      robot::to_string(s.phase), s.robot_ok ? "robot ok" : "ROBOT STALE",
      s.other_command_writers ? " OTHER WRITER" : "", s.xr_fresh ? "ok" : "--",
      s.engaged[0] ? 'L' : '-', s.engaged[1] ? 'R' : '-', r.recording ? "REC" : "   ", r.episode_s,
      r.proprio_hz, r.frames_hz, r.commands_hz, static_cast<unsigned long long>(r.dropped),
      l.xr_age_p50, l.ik_p50, l.ik_p99, l.publish_p50, l.loop_hz,
      gigabytes(r.disk_free_bytes).c_str());
  std::string out = line;
  if (web && web->bad_messages > 0) out += "| xr bad " + std::to_string(web->bad_messages) + " ";
  if (s.implausible_steps > 0) out += "| glitch " + std::to_string(s.implausible_steps) + " ";
  return out;
}
}  // namespace

int run_teleop(const TeleopRunConfig& cfg, const std::atomic<bool>& stop,
               std::vector<std::filesystem::path>* saved, const char* prog) {
  // Declared first: callbacks below use it until the source and session are gone. Every line
  // for the operator goes through it: a stalled terminal never stalls the control loop.
  const bool tty = stderr_is_tty();
  TerminalPrinter printer(prog, tty);
  auto source = make_xr_source(cfg);
  auto* server = dynamic_cast<xr::WebXrServer*>(source.get());
  // The operator's view: the LiDAR input's clouds reach it through the relay (declared before
  // the inputs: their threads push into it until they are gone).
  const bool view_on = server && cfg.view;
  view::CloudRelay relay;
  recorder::CloudTap tap;
  if (view_on) tap = [&relay](int64_t t, std::span<const float> xyz) { relay.push(t, xyz); };
  EmbeddedRobot robot(cfg);
  std::unique_ptr<recorder::WireRecorder> rec;
  if (!cfg.record_dir.empty()) rec = robot.make_recorder(cfg, tap);
  std::unique_ptr<lidar::LivoxUdpSource> view_lidar;
  if (view_on && !rec) {
    try {
      view_lidar = robot.open_view_lidar(cfg, tap);
    } catch (const std::exception& e) {
      printer.line(std::string("warning: the headset shows no LiDAR cloud: ") + e.what());
    }
  }
  robot.start_sim();
  session::SessionOptions so = cfg.session;
  so.link.dds = robot.dds();
  so.link.arm_topic =
      cfg.arm_topic == "lowcmd" ? robot::ArmTopic::kLowCmd : robot::ArmTopic::kArmSdk;
  so.link.loco_output =
      cfg.loco_output == "topic" ? robot::LocoOutput::kTopic : robot::LocoOutput::kUnitree;
  so.teleop.filter.ramp_up_s = so.teleop.filter.ramp_down_s = cfg.ramp_s;
  if (!cfg.save_xr_trace.empty()) so.save_xr_trace = cfg.save_xr_trace;
  session::TeleopSession session(so, *source, rec.get());
  if (view_on && !rec && !robot.simulated() && !cfg.lidar_topic.empty())
    session.link().on_point_cloud(cfg.lidar_topic, [tap](const robot::PointCloud2& c, int64_t t) {
      try {
        tap(t, recorder::pointcloud2_xyz(c));
      } catch (const lidar::LidarError&) {  // not shown (the recorder counts such clouds)
      }
    });
  std::unique_ptr<view::OperatorView> view;
  std::unique_ptr<view::CloudRelay::Attachment> view_attached;
  if (view_on) {
    view::OperatorViewOptions vo;
    vo.max_full_points = cfg.view_points;
    vo.seed = cfg.seed;
    view = std::make_unique<view::OperatorView>(session, *server, vo);
    view_attached = relay.attach(*view);
  }
  // One line for the operator, above the status line.
  auto say = [&printer](const std::string& m) { printer.line(m); };
  session.on_message(say);
  auto web_stats = [server]() -> std::optional<xr::WebXrStats> {
    if (!server) return std::nullopt;
    return server->stats();
  };
  std::atomic<bool> done{false};
  std::thread status_thread([&] {
    int ticks = 0;
    while (!done) {
      // On the process's clock: a simulated one keeps the snapshots 100 ms of it apart.
      omnidp::sleep_for_ns(cfg.on_sim_snapshot ? 100'000'000 : 250'000'000);
      if (cfg.on_sim_snapshot)
        if (const auto snap = robot.sim_snapshot())
          cfg.on_sim_snapshot(*snap, omnidp::host_time_ns());
      if (!tty || done || (cfg.on_sim_snapshot && ++ticks % 3 != 0)) continue;
      printer.status(status_line(session.status(), web_stats()));
    }
  });
  // By value: `say` itself dies before the server; the printer it uses outlives it.
  if (server) server->on_event([say](const std::string& e) { say("webxr: " + e); });
  std::unique_ptr<KeyReader> keys;
  if (cfg.keyboard) keys = std::make_unique<KeyReader>(session);
  std::cerr << prog << ": " << source_description(cfg, *source) << " -> " << robot.description()
            << (rec ? ", recording into " + cfg.record_dir.string()
                    : std::string(", not recording"))
            << "\n";
  if (keys && keys->active())
    std::cerr << prog
              << ": keys: s start, y save success, n save failure, u save unlabelled, "
                 "d discard, q quit\n";
  // The recorder's link is a participant of its own: it discovers the simulator's or robot's
  // writers and the session's by itself. An episode started before it hears them records
  // those joints as NaN, which the simulator's clock (--speed 0: ~1 s of trace before the
  // first episode passes in ~0.1 s) made happen in about 5 % of generated episodes. The
  // simulator always sends the hands; a G1 may have none (the session says so itself).
  if (rec)
    wait_until_recorder_hears(*rec, session.link(), robot.simulated(), stop,
                              [&printer](const std::string& w) { printer.line("warning: " + w); });
  int rc = 0;
  try {
    session.run(stop);
  } catch (...) {
    done = true;
    status_thread.join();
    throw;
  }
  done = true;
  status_thread.join();
  keys.reset();
  if (cfg.on_sim_snapshot)
    if (const auto snap = robot.sim_snapshot()) cfg.on_sim_snapshot(*snap, omnidp::host_time_ns());
  const auto sim_error = robot.stop_sim();
  if (server) server->flush_events();
  const auto st = session.status();
  const auto ms = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return std::string(b);
  };
  // Through the printer, after the lines still queued.
  std::ostringstream summary;
  summary << st.steps << " control steps (" << st.steps_on_xr_frame << " on XR frames, "
          << st.overruns << " overran, IK reached on "
          << (st.steps ? std::to_string(100 * st.steps_ik_ok / st.steps) + " %" : "none") << "), "
          << st.episodes_saved << " episodes saved, " << st.episodes_discarded << " discarded; "
          << "XR->wire p50 " << ms(st.latency.xr_to_wire_p50) << " ms p99 "
          << ms(st.latency.xr_to_wire_p99) << " ms, IK p50 " << ms(st.latency.ik_p50) << " ms p99 "
          << ms(st.latency.ik_p99) << " ms";
  if (st.implausible_steps > 0)
    summary << "; " << st.implausible_steps << " steps held on implausible XR poses";
  printer.line(summary.str());
  if (const auto w = web_stats()) {
    std::ostringstream web;
    web << "WebXR: " << w->sessions << " page sessions, " << w->messages << " XR frames, "
        << w->bad_messages << " bad messages, " << w->refused << " refused (token), "
        << w->timed_out << " timed out, " << w->evicted << " slow connections closed, "
        << w->bad_requests << " bad HTTP requests, " << w->protocol_errors
        << " WebSocket protocol errors, " << w->take_overs << " take-overs";
    if (w->bad_messages > 0) web << "; last bad message: " << w->last_error;
    printer.line(web.str());
  }
  if (view) {
    const auto v = view->stats();
    const auto w = web_stats();
    char line[320];
    std::snprintf(line, sizeof line,
                  "view: %llu LiDAR clouds in, %llu cloud messages out (%.2f ms each to make), "
                  "%llu robot, %llu HUD; to pages %llu messages, %.1f MB, %llu replaced unsent; "
                  "view thread CPU %.2f s",
                  static_cast<unsigned long long>(v.clouds_in),
                  static_cast<unsigned long long>(v.clouds_out), v.encode_ms_mean,
                  static_cast<unsigned long long>(v.robot_out),
                  static_cast<unsigned long long>(v.hud_out),
                  static_cast<unsigned long long>(w ? w->view_messages : 0),
                  w ? static_cast<double>(w->view_bytes) / 1e6 : 0.0,
                  static_cast<unsigned long long>(w ? w->view_replaced : 0), v.thread_cpu_s);
    printer.line(line);
  }
  for (const auto& p : session.saved()) std::cout << p.string() << "\n";
  if (saved) *saved = session.saved();
  if ((rec && rec->failed()) || st.episodes_failed > 0) rc = 1;
  if (sim_error) {
    printer.line("error: " + *sim_error);
    rc = 1;
  }
  if (st.episodes_failed > 0)
    printer.line(std::to_string(st.episodes_failed) +
                 " episode(s) could not be saved: run omnidp recover " + cfg.record_dir.string() +
                 " once there is space");
  return rc;
}

Run add_teleop(CLI::App& app) {
  auto cfg = std::make_shared<TeleopRunConfig>();
  auto* cmd = app.add_subcommand(
      "teleop",
      "Drive the G1 (default: the embedded simulator) from a Quest 3 (WebXR) or an XR "
      "trace; record episodes with --record");
  add_teleop_options(*cmd, *cfg);
  return [cfg, cmd]() {
    if (cfg->robot) apply_robot_defaults(*cmd, cfg->dds);
    return run_teleop(*cfg, stop_on_signals(), nullptr, "omnidp teleop");
  };
}

}  // namespace omnidp::app
