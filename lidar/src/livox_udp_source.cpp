#include "omnidp/lidar/livox_udp_source.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "omnidp/clock.hpp"

namespace omnidp::lidar {
namespace {

int open_udp(const std::string& address, uint16_t port, int buffer_bytes, uint16_t& bound) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "LiDAR UDP socket");
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    ::close(fd);
    throw std::system_error(EINVAL, std::generic_category(),
                            "LiDAR UDP: '" + address + "' is not an IPv4 address");
  }
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::system_error(err, std::generic_category(),
                            "LiDAR UDP: cannot listen on " + address + ":" + std::to_string(port));
  }
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  bound = ntohs(a.sin_port);
  return fd;
}

}  // namespace

struct LivoxUdpSource::Impl {
  LivoxUdpOptions options;
  FrameHandler on_frame;
  ImuHandler on_imu;
  int point_fd = -1, imu_fd = -1;
  uint16_t point_port = 0, imu_port = 0;
  std::atomic<bool> running{true};
  std::thread thread;
  mutable std::mutex mutex;  // guards the pipeline state read by stats()
  LivoxDecoder decoder;
  FrameAssembler assembler;
  ClockMapper clock;
  uint64_t datagrams = 0;

  Impl(const LivoxUdpOptions& o) : options(o), decoder(o.decoder), assembler(o.assembler) {}

  // Frames and IMU samples decoded under the lock, handed to the callbacks after it is released:
  // a handler may take its own locks (the recorder's), and stats() may be called by a thread
  // that holds them. Never call out while holding `mutex`.
  struct Ready {
    std::vector<HostFrame> frames;
    std::optional<std::pair<LivoxImuSample, int64_t>> imu;
  };

  void take_ready(Ready& out) {  // mutex held
    for (AssembledFrame& f : assembler.take_ready()) {
      HostFrame hf;
      hf.t_ns = clock.to_host(f.last_point_ns);
      hf.frame = std::move(f);
      out.frames.push_back(std::move(hf));
    }
  }

  void hand_over(Ready& ready) {  // mutex not held; receive thread (or stop() after the join)
    if (ready.imu && on_imu) on_imu(ready.imu->first, ready.imu->second);
    if (on_frame)
      for (HostFrame& f : ready.frames) on_frame(std::move(f));
    ready.frames.clear();
    ready.imu.reset();
  }

  void handle(std::span<const uint8_t> datagram, int64_t host_ns, PointBuffer& scratch) {
    Ready ready;
    {
      std::lock_guard lock(mutex);
      ++datagrams;
      LivoxHeader h;
      std::optional<LivoxImuSample> imu;
      scratch.clear();
      if (decoder.decode(datagram, h, scratch, imu) != PacketError::kNone) return;
      // The sensor's clock started again: the frames still pending are on the old clock, mapped
      // with the old offset before the new one is taken.
      if (clock.restarts_at(imu              ? imu->t_ns
                            : scratch.size() ? scratch.t_ns.back()
                                             : 0) &&
          (imu || scratch.size())) {
        assembler.flush();
        take_ready(ready);
      }
      if (imu) {
        clock.observe(imu->t_ns, host_ns);
        ready.imu.emplace(*imu, clock.to_host(imu->t_ns));
      } else {
        if (scratch.size() == 0) return;
        clock.observe(scratch.t_ns.back(), host_ns);
        assembler.add(h, scratch);
        take_ready(ready);
      }
    }
    hand_over(ready);
  }

  void run() {
    std::vector<uint8_t> buf(65536);
    PointBuffer scratch;
    pollfd fds[2] = {{point_fd, POLLIN, 0}, {imu_fd, POLLIN, 0}};
    const nfds_t nfds = imu_fd >= 0 ? 2 : 1;
    while (running) {
      if (::poll(fds, nfds, 100) <= 0) continue;
      for (nfds_t i = 0; i < nfds; ++i) {
        if (!(fds[i].revents & POLLIN)) continue;
        // Drain what is queued, then poll again.
        while (true) {
          const ssize_t n = ::recv(fds[i].fd, buf.data(), buf.size(), MSG_DONTWAIT);
          if (n < 0) break;
          handle(std::span(buf.data(), static_cast<size_t>(n)), host_time_ns(), scratch);
        }
      }
    }
  }
};

LivoxUdpSource::LivoxUdpSource(const LivoxUdpOptions& options, FrameHandler on_frame,
                               ImuHandler on_imu)
    : impl_(std::make_unique<Impl>(options)) {
  options.assembler.validate();
  Impl& m = *impl_;
  m.on_frame = std::move(on_frame);
  m.on_imu = std::move(on_imu);
  m.point_fd =
      open_udp(options.bind_address, options.point_port, options.socket_buffer_bytes, m.point_port);
  if (options.receive_imu) {
    try {
      m.imu_fd = open_udp(options.bind_address, options.imu_port, 1 << 20, m.imu_port);
    } catch (...) {
      ::close(m.point_fd);
      throw;
    }
  }
  m.thread = std::thread([this] { impl_->run(); });
}

LivoxUdpSource::~LivoxUdpSource() { stop(); }

void LivoxUdpSource::stop() {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  m.running = false;
  m.thread.join();
  Impl::Ready ready;
  {
    std::lock_guard lock(m.mutex);
    m.assembler.flush();
    m.take_ready(ready);
  }
  m.hand_over(ready);
  if (m.point_fd >= 0) ::close(m.point_fd);
  if (m.imu_fd >= 0) ::close(m.imu_fd);
  m.point_fd = m.imu_fd = -1;
}

LivoxUdpStats LivoxUdpSource::stats() const {
  std::lock_guard lock(impl_->mutex);
  LivoxUdpStats s;
  s.datagrams = impl_->datagrams;
  s.decode = impl_->decoder.stats();
  s.assembly = impl_->assembler.stats();
  s.clock_offset_ns = impl_->clock.offset_ns();
  s.clock_restarts = impl_->clock.restarts();
  return s;
}

uint16_t LivoxUdpSource::point_port() const { return impl_->point_port; }
uint16_t LivoxUdpSource::imu_port() const { return impl_->imu_port; }

}  // namespace omnidp::lidar
