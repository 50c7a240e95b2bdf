#pragma once
// Groups per-point time-stamped LiDAR points into fixed-period frames by sensor time, tolerant
// of lost and reordered packets (pure, no I/O).

#include <cstdint>
#include <deque>
#include <vector>

#include "omnidp/lidar/livox_packet.hpp"

namespace omnidp::lidar {

struct FrameAssemblerOptions {
  int64_t frame_period_ns = 100'000'000;     // 10 Hz frames [ns]
  int64_t reorder_window_ns = 20'000'000;    // wait this long past a frame's end for late packets
  int64_t max_time_jump_ns = 5'000'000'000;  // larger jumps restart the assembler [ns]
  void validate() const;
};

/// All points whose sensor time falls in [start_ns, start_ns + period).
struct AssembledFrame {
  uint64_t start_ns = 0;       // window start, sensor clock [ns] (a multiple of the period)
  uint64_t end_ns = 0;         // window end (exclusive)
  uint64_t last_point_ns = 0;  // latest point in the frame, sensor clock
  PointBuffer points;
  uint32_t packets = 0;       // packets that contributed
  uint32_t lost_packets = 0;  // udp_cnt gaps inside the window (estimate)
};

struct FrameAssemblerStats {
  uint64_t frames = 0;
  uint64_t late_points = 0;  // arrived after their frame was emitted: dropped
  uint64_t lost_packets = 0;
  uint64_t restarts = 0;  // sensor clock jumped
};

class FrameAssembler {
 public:
  explicit FrameAssembler(FrameAssemblerOptions options = {});
  /// Adds one decoded packet's points (header for udp_cnt). Complete frames become ready.
  void add(const LivoxHeader& header, const PointBuffer& points);
  /// Frames completed so far, oldest first; the caller takes them.
  std::vector<AssembledFrame> take_ready();
  /// Completes every pending window (end of stream).
  void flush();
  const FrameAssemblerStats& stats() const { return stats_; }

 private:
  struct Window {
    AssembledFrame frame;
    std::vector<uint16_t> udp_cnts;
  };
  Window& window_for(uint64_t start_ns);
  void emit_until(uint64_t boundary_ns);
  void emit(Window& w);

  FrameAssemblerOptions options_;
  std::deque<Window> pending_;  // ordered by start
  std::vector<AssembledFrame> ready_;
  uint64_t emitted_until_ns_ = 0;  // every window before this is out
  uint64_t max_seen_ns_ = 0;
  bool started_ = false;
  FrameAssemblerStats stats_;
};

/// Maps a sensor clock onto the host clock: offset = the smallest (host receive − sensor time)
/// seen recently, i.e. the least-delayed packet (network delay only adds).
/// A sensor clock that goes back by more than `restart_ns` (a MID-360 powered off and on
/// without time sync starts again near 0) restarts the estimate at once: the old offset would
/// otherwise hold for the whole window and put the new frames decades in the past. A clock that
/// jumps forward (time sync) needs nothing: its smaller offset wins at once. A receiver that
/// stalls and then reads its backlog only sees larger offsets, which never win.
class ClockMapper {
 public:
  explicit ClockMapper(int64_t window_ns = 10'000'000'000, int64_t restart_ns = 1'000'000'000)
      : window_ns_(window_ns), restart_ns_(restart_ns) {}
  /// One observation: a packet whose last point has sensor time `sensor_ns` arrived at `host_ns`.
  void observe(uint64_t sensor_ns, int64_t host_ns);
  /// Whether observing `sensor_ns` restarts the estimate: map what is pending first.
  bool restarts_at(uint64_t sensor_ns) const {
    return have_ && sensor_ns + static_cast<uint64_t>(restart_ns_) < max_sensor_ns_;
  }
  bool ready() const { return have_; }
  int64_t to_host(uint64_t sensor_ns) const { return static_cast<int64_t>(sensor_ns) + offset_ns_; }
  int64_t offset_ns() const { return offset_ns_; }
  uint64_t restarts() const { return restarts_; }  // sensor clock restarts seen

 private:
  int64_t window_ns_, restart_ns_;
  std::deque<std::pair<int64_t, int64_t>> recent_;  // (host_ns, host - sensor)
  int64_t offset_ns_ = 0;
  uint64_t max_sensor_ns_ = 0;
  uint64_t restarts_ = 0;
  bool have_ = false;
};

}  // namespace omnidp::lidar
