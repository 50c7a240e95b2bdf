#pragma once
// Receives a MID-360's Livox SDK2 UDP packets and delivers assembled frames on the host clock.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "omnidp/lidar/frame_assembler.hpp"
#include "omnidp/lidar/livox_packet.hpp"

namespace omnidp::lidar {

struct LivoxUdpOptions {
  std::string bind_address = "0.0.0.0";   // host address to listen on (tests: 127.0.0.1)
  uint16_t point_port = kLivoxPointPort;  // 0: any free port (see point_port())
  uint16_t imu_port = kLivoxImuPort;      // 0: any free port
  bool receive_imu = true;
  FrameAssemblerOptions assembler;
  LivoxDecoderOptions decoder;
  int socket_buffer_bytes = 8 << 20;  // kernel receive buffer, absorbs bursts
};

/// One frame: points of one period, with its time on the host clock.
struct HostFrame {
  int64_t t_ns =
      0;  // host clock (omnidp::host_time_ns) of the frame's last point (sensor time + offset)
  AssembledFrame frame;
};

struct LivoxUdpStats {
  uint64_t datagrams = 0;
  LivoxDecodeStats decode;
  FrameAssemblerStats assembly;
  int64_t clock_offset_ns = 0;  // host − sensor
  uint64_t clock_restarts = 0;  // the sensor's clock went back (power cycle): offset estimated anew
};

/// Owns the sockets and one receive thread. Callbacks run on that thread with no lock of this
/// source held: a handler may take its own locks, and stats() may be called under them.
class LivoxUdpSource {
 public:
  using FrameHandler = std::function<void(HostFrame&&)>;
  using ImuHandler = std::function<void(const LivoxImuSample&, int64_t host_t_ns)>;
  /// Binds the sockets (throws std::system_error naming address and port) and starts.
  LivoxUdpSource(const LivoxUdpOptions& options, FrameHandler on_frame, ImuHandler on_imu = {});
  ~LivoxUdpSource();
  LivoxUdpSource(const LivoxUdpSource&) = delete;
  LivoxUdpSource& operator=(const LivoxUdpSource&) = delete;

  /// Stops the thread and delivers the frames still pending. Idempotent.
  void stop();
  LivoxUdpStats stats() const;
  uint16_t point_port() const;
  uint16_t imu_port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::lidar
