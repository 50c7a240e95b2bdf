// LivoxUdpSource over real UDP sockets on loopback.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <thread>

#include "omnidp/lidar/livox_udp_source.hpp"

using namespace omnidp::lidar;
using namespace std::chrono_literals;

namespace {
class Sender {
 public:
  explicit Sender(uint16_t port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~Sender() { close(fd_); }
  void send(const std::vector<uint8_t>& b) {
    sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }

 private:
  int fd_;
  sockaddr_in to_{};
};
}  // namespace

TEST(LivoxUdpSource, AssemblesFramesFromRealDatagrams) {
  std::mutex mu;
  std::vector<HostFrame> frames;
  std::vector<LivoxImuSample> imus;
  LivoxUdpOptions o;
  o.bind_address = "127.0.0.1";
  o.point_port = 0;
  o.imu_port = 0;
  LivoxUdpSource source(
      o,
      [&](HostFrame&& f) {
        std::lock_guard lock(mu);
        frames.push_back(std::move(f));
      },
      [&](const LivoxImuSample& s, int64_t) {
        std::lock_guard lock(mu);
        imus.push_back(s);
      });
  Sender points(source.point_port()), imu(source.imu_port());
  // 350 ms of sensor time sent in real time: 3 complete frames and a partial one.
  const uint64_t t0 = 5'000'000'000;
  std::vector<float> xyz(96 * 3, 0.5f);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < 730; ++k) {
    LivoxHeader h;
    h.data_type = 1;
    h.udp_cnt = static_cast<uint16_t>(k);
    h.time_interval = 4800;  // 0.48 ms
    h.timestamp_ns = t0 + static_cast<uint64_t>(k) * 480'000;
    points.send(encode_livox_points(h, xyz, {}));
    if (k % 100 == 0) imu.send(encode_livox_imu({}, {h.timestamp_ns, {0, 0, 1}, {0, 0, -1}}));
    if (k % 10 == 9)
      std::this_thread::sleep_until(start + std::chrono::microseconds(480) * (k + 1));
  }
  points.send(std::vector<uint8_t>(10, 0xEE));  // garbage: counted, skipped
  const auto deadline = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (source.stats().datagrams >= 730 + 8 + 1) break;
    std::this_thread::sleep_for(10ms);
  }
  source.stop();  // flushes the partial frame
  const LivoxUdpStats s = source.stats();
  EXPECT_EQ(s.decode.skipped[static_cast<size_t>(PacketError::kTooShort)], 1u);
  std::lock_guard lock(mu);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].frame.start_ns, t0);
  EXPECT_NEAR(static_cast<double>(frames[1].frame.points.size()), 20000, 100);
  size_t total = 0;
  for (const auto& f : frames) total += f.frame.points.size();
  EXPECT_EQ(total, 730u * 96);
  EXPECT_EQ(imus.size(), 8u);
  // Host time follows sensor time through one offset (up to the estimate's jitter).
  EXPECT_NEAR(static_cast<double>(frames[2].t_ns - frames[1].t_ns),
              static_cast<double>(frames[2].frame.last_point_ns - frames[1].frame.last_point_ns),
              3e6);
}

TEST(LivoxUdpSource, ABusyPortIsAClearError) {
  LivoxUdpOptions o;
  o.bind_address = "127.0.0.1";
  o.point_port = 0;
  o.receive_imu = false;
  LivoxUdpSource first(o, [](HostFrame&&) {});
  o.point_port = first.point_port();
  // SO_REUSEADDR lets UDP share; an address that is not ours cannot be bound.
  o.bind_address = "10.255.255.1";
  try {
    LivoxUdpSource second(o, [](HostFrame&&) {});
    FAIL();
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 10.255.255.1"), std::string::npos)
        << e.what();
  }
}

// The frame handler runs with no lock of the source held: a handler that takes a lock which
// another thread holds while it asks the source for its stats must not deadlock (the recorder's
// status line did exactly that). Fails on a source that calls the handler under its own lock.
TEST(LivoxUdpSource, HandlerMayTakeALockHeldAroundStats) {
  std::mutex theirs;  // the recorder's mutex, say
  std::atomic<uint64_t> delivered{0}, stats_calls{0};
  std::atomic<bool> stop{false}, finished{false};
  LivoxUdpOptions o;
  o.bind_address = "127.0.0.1";
  o.point_port = 0;
  o.receive_imu = false;
  o.assembler.frame_period_ns = 1'000'000;  // a frame per ms: many chances to interleave
  o.assembler.reorder_window_ns = 500'000;
  std::unique_ptr<LivoxUdpSource> source;
  source = std::make_unique<LivoxUdpSource>(o, [&](HostFrame&&) {
    std::lock_guard lock(theirs);
    ++delivered;
  });
  // Fails loudly instead of hanging the suite.
  std::thread watchdog([&] {
    const auto end = std::chrono::steady_clock::now() + 30s;
    while (!finished && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
    if (!finished) {
      std::fprintf(stderr,
                   "DEADLOCK: %llu frames delivered, %llu stats calls, then nothing for 30 s\n",
                   static_cast<unsigned long long>(delivered.load()),
                   static_cast<unsigned long long>(stats_calls.load()));
      std::_Exit(1);
    }
  });
  std::vector<std::thread> askers;
  for (int i = 0; i < 2; ++i)
    askers.emplace_back([&] {
      while (!stop) {
        {
          std::lock_guard lock(theirs);
          source->stats();
          ++stats_calls;
        }
        std::this_thread::sleep_for(20us);  // let the handler in
      }
    });
  Sender points(source->point_port());
  std::vector<float> xyz(96 * 3, 0.5f);
  const uint64_t t0 = 5'000'000'000;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; delivered < 2000 && std::chrono::steady_clock::now() - start < 20s; ++k) {
    LivoxHeader h;
    h.data_type = 1;
    h.udp_cnt = static_cast<uint16_t>(k);
    h.time_interval = 4800;
    h.timestamp_ns = t0 + static_cast<uint64_t>(k) * 480'000;
    points.send(encode_livox_points(h, xyz, {}));
    if (k % 8 == 7) std::this_thread::sleep_for(200us);
  }
  stop = true;
  for (auto& t : askers) t.join();
  source->stop();
  finished = true;
  watchdog.join();
  EXPECT_GE(delivered.load(), 2000u);
  EXPECT_GT(stats_calls.load(), 1000u);
}
