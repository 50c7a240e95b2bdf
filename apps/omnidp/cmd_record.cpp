#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "omnidp/lidar/livox_packet.hpp"
#include "omnidp/recorder/wire_input.hpp"
#include "terminal.hpp"

namespace omnidp::app {

namespace {

struct RecordConfig {
  recorder::WireRecorderOptions options;
  double duration_s = 0;
  std::string lidar_udp = "0.0.0.0:56301";
  bool verify_crc = false;
  std::string lidar_topic;
  std::string precision = "float32";
  int success = -1;
  bool robot = false;
};
}  // namespace

Run add_record(CLI::App& app) {
  auto cfg = std::make_shared<RecordConfig>();
  auto* cmd = app.add_subcommand(
      "record", "Record one episode from the G1 (or simulator) and MID-360 on the wire");
  cmd->add_option("--out", cfg->options.out_dir, "Dataset directory")->capture_default_str();
  cmd->add_option("--duration", cfg->duration_s, "Episode length [s]; 0 = until Ctrl-C / SIGTERM")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_flag("--robot", cfg->robot,
                "Record the G1: DDS domain 0 on the interface with a 192.168.123.x address "
                "(unless --domain / --iface)");
  add_dds_options(*cmd, cfg->options.dds);
  cmd->add_flag(
      "--lidar-verify-crc", cfg->verify_crc,
      "Check each Livox packet's CRC-32 and reject mismatches (off by default, as in Livox's SDK)");
  cmd->add_option("--lidar-udp", cfg->lidar_udp,
                  "[HOST:]PORT to receive Livox packets on (IMU: PORT+100)")
      ->capture_default_str();
  cmd->add_option("--lidar-topic", cfg->lidar_topic,
                  "Take LiDAR frames from this PointCloud2 topic (e.g. rt/livox/lidar) instead");
  cmd->add_option("--task", cfg->options.writer.task, "Task description stored in the episode");
  cmd->add_option("--operator", cfg->options.writer.operator_name,
                  "Operator stored in the episode");
  cmd->add_flag("--sim", cfg->options.writer.sim,
                "Mark the episode as recorded from the simulator");
  cmd->add_option("--success", cfg->success, "Label: 1 success, 0 failure, -1 none")
      ->check(CLI::Range(-1, 1))
      ->capture_default_str();
  cmd->add_option("--lidar-precision", cfg->precision, "float32 (lossless) or mm (scale-offset)")
      ->check(CLI::IsMember({"float32", "mm"}))
      ->capture_default_str();
  return [cfg, cmd]() {
    if (cfg->robot) apply_robot_defaults(*cmd, cfg->options.dds);
    recorder::WireRecorderOptions o = cfg->options;
    if (!cfg->lidar_topic.empty()) {
      o.lidar_input = recorder::LidarInput::kPointCloud2;
      o.pointcloud2_topic = cfg->lidar_topic;
    } else {
      parse_endpoint(cfg->lidar_udp, "--lidar-udp", o.udp.bind_address, o.udp.point_port, false, 1,
                     65435);
      o.udp.imu_port = static_cast<uint16_t>(o.udp.point_port + 100);
      o.udp.decoder.verify_crc = cfg->verify_crc;
    }
    if (cfg->precision == "mm") o.writer.lidar_precision = dataset::LidarPrecision::kMillimetre;
    const std::atomic<bool>& stop = stop_on_signals();
    const bool tty = stderr_is_tty();
    // One thread writes the terminal: a stalled terminal never stalls the writer thread. Made
    // before the recorder, so it outlives the recorder's warning callback on every path.
    auto printer = std::make_unique<TerminalPrinter>("omnidp record", tty);
    recorder::WireRecorder rec(o);
    // Discovery takes a moment: start when the robot is heard (or after 2 s regardless).
    if (!rec.wait_for_robot(2.0))
      std::cerr << "omnidp record: no rt/lowstate yet on domain " << o.dds.domain_id
                << "; recording anyway (try omnidp doctor)\n";
    else  // and briefly for the hands, whose writers it discovers one by one (a G1 may have none)
      rec.wait_until_heard({}, true, 1.0, stop);
    rec.on_warning([p = printer.get()](const std::string& w) { p->line("warning: " + w); });
    rec.start_episode();
    const auto start = std::chrono::steady_clock::now();
    while (!stop && !rec.failed()) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (cfg->duration_s > 0 && t >= cfg->duration_s) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (tty) {
        const auto s = rec.stats();
        char line[220];
        std::snprintf(line, sizeof line,
                      "  %.1f s  proprio %.0f Hz  lidar %.1f Hz  commands %.0f Hz  dropped %llu  "
                      "disk free %s ",
                      s.episode_s, s.proprio_hz, s.frames_hz, s.commands_hz,
                      static_cast<unsigned long long>(s.dropped),
                      gigabytes(s.disk_free_bytes).c_str());
        printer->status(line);
      }
    }
    const auto s = rec.stats();
    std::optional<std::filesystem::path> path;
    std::string finalize_error;
    try {
      path = rec.stop_episode(cfg->success);
    } catch (const std::exception& e) {  // e.g. the disk is still full
      finalize_error = e.what();
    }
    rec.on_warning(nullptr);
    printer.reset();  // what it still has is written; the summary follows
    std::cerr << "omnidp record: " << s.proprio << " proprio, " << s.frames << " frames, "
              << s.commands << " commands";
    if (s.dropped) std::cerr << ", " << s.dropped << " DROPPED (queue full)";
    if (s.arm_sdk_crc_absent + s.arm_sdk_crc_bad)
      std::cerr << " (" << s.arm_sdk_crc_absent << " on rt/arm_sdk without a CRC, "
                << s.arm_sdk_crc_bad << " with a wrong one: accepted, as the G1 does)";
    if (s.commands_dropped)
      std::cerr << ", " << s.commands_dropped
                << " commands DROPPED (no CRC on rt/lowcmd, or invalid)";
    if (s.sparse_frames) std::cerr << ", " << s.sparse_frames << " sparse LiDAR frames";
    for (size_t e = 1; e < s.lidar_rejected.size(); ++e)
      if (s.lidar_rejected[e])
        std::cerr << ", " << s.lidar_rejected[e] << " Livox packets rejected ("
                  << lidar::to_string(static_cast<lidar::PacketError>(e)) << ")";
    if (s.lidar_absurd_points)
      std::cerr << ", " << s.lidar_absurd_points << " absurd LiDAR points dropped";
    if (s.lidar_late_points)
      std::cerr << ", " << s.lidar_late_points << " late LiDAR points dropped";
    if (s.lidar_lost_packets)
      std::cerr << ", " << s.lidar_lost_packets << " Livox packets lost (udp_cnt gaps)";
    if (s.lidar_clock_restarts)
      std::cerr << ", the LiDAR's clock started again " << s.lidar_clock_restarts
                << " time(s) (power cycle; re-synchronised)";
    for (int h = 0; h < 2; ++h)
      if (s.hand_unheard_rows[h])
        std::cerr << ", " << s.hand_unheard_rows[h] << " rows without the "
                  << (h ? "right" : "left") << " hand (NaN)";
    if (s.proprio_gaps)
      std::cerr << ", " << s.proprio_gaps << " joint-state gaps (longest "
                << s.max_proprio_gap_ns / 1'000'000 << " ms)";
    if (s.frames_out_of_order)
      std::cerr << ", " << s.frames_out_of_order
                << " LiDAR frames LEFT OUT (not after the previous one)";
    if (s.frame_gaps)
      std::cerr << ", " << s.frame_gaps << " LiDAR frame gaps (longest "
                << s.max_frame_gap_ns / 1'000'000 << " ms)";
    if (s.proprio == 0)
      std::cerr
          << "; no rt/lowstate arrived: is the robot or `omnidp sim` running? (try omnidp doctor)";
    if (s.frames == 0) std::cerr << "; no LiDAR frames arrived";
    std::cerr << "\n";
    if (!s.error.empty() || !finalize_error.empty()) {
      std::cerr << "omnidp record: error: recording stopped: "
                << (s.error.empty() ? finalize_error : s.error) << "\n";
      if (path) {
        std::cerr << "omnidp record: the episode up to the error is saved\n";
        std::cout << path->string() << "\n";
      } else {
        std::cerr << "omnidp record: what was written is kept in the .partial: free some space, "
                     "then run `omnidp recover "
                  << o.out_dir.string() << "`\n";
      }
      return 1;
    }
    if (path) std::cout << path->string() << "\n";
    return 0;
  };
}

}  // namespace omnidp::app
