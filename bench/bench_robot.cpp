// DDS link benchmarks on loopback, printed as numbers:
//  - one-way latency of rt/lowstate at 500 Hz, Fast DDS -> Fast DDS and CycloneDDS -> Fast DDS
//    (sender in its own process, send time in the message, same host clock);
//  - PointCloud2 throughput at 20k points (x, y, z, intensity float32) per message.
// usage: bench_robot [SECONDS]   (internal: --send-states DOMAIN S | --send-clouds DOMAIN S)
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/robot/dds_wire.hpp"

using namespace omnidp::robot;
using namespace std::chrono;

namespace {

DdsOptions lo(int domain) {
  DdsOptions o;
  o.domain_id = domain;
  o.iface = "lo";
  return o;
}

int send_states(int domain, double seconds) {
  DdsWire wire(lo(domain));
  const auto start = steady_clock::now();
  LowState s;
  for (uint32_t k = 0; steady_clock::now() - start < duration<double>(seconds); ++k) {
    s.tick = k;
    const int64_t t = omnidp::host_time_ns();
    s.reserve[2] = static_cast<uint32_t>(t);
    s.reserve[3] = static_cast<uint32_t>(static_cast<uint64_t>(t) >> 32);
    wire.publish(topic::kLowState, s);
    std::this_thread::sleep_until(start + microseconds(2000) * (k + 1));
  }
  return 0;
}

int send_clouds(int domain, double seconds) {
  DdsWire wire(lo(domain));
  PointCloud2 c;
  c.width = 20000;
  c.point_step = 16;
  c.row_step = c.width * c.point_step;
  c.frame_id = "livox_frame";
  for (uint32_t i = 0; i < 4; ++i) c.fields.push_back({std::string(1, "xyzi"[i]), i * 4, 7, 1});
  c.fields[3].name = "intensity";
  c.data.resize(c.row_step);
  for (size_t i = 0; i < c.data.size(); ++i) c.data[i] = static_cast<uint8_t>(i * 7);
  std::this_thread::sleep_for(milliseconds(800));  // let the reader match first
  const auto start = steady_clock::now();
  while (steady_clock::now() - start < duration<double>(seconds)) {
    const int64_t t = omnidp::host_time_ns();
    c.stamp_sec = static_cast<int32_t>(t / 1'000'000'000);
    c.stamp_nanosec = static_cast<uint32_t>(t % 1'000'000'000);
    wire.publish(topic::kLivoxLidar, c);
    std::this_thread::sleep_for(microseconds(500));
  }
  return 0;
}

pid_t spawn(const std::vector<std::string>& args, const char* env) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (env) putenv(const_cast<char*>(env));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

void latency(const char* label, int domain, const std::vector<std::string>& args, const char* env) {
  // Before the wire: its callback uses them until the wire is gone.
  std::mutex mu;
  std::vector<double> us;
  int64_t first = 0, last = 0;
  uint64_t n = 0;
  const int64_t warmup_until = omnidp::host_time_ns() + 1'000'000'000;
  DdsWire wire(lo(domain));
  wire.on_low_state(topic::kLowState, [&](const LowState& s, int64_t t) {
    const int64_t sent = static_cast<int64_t>(s.reserve[2] | (uint64_t(s.reserve[3]) << 32));
    if (t < warmup_until) return;
    std::lock_guard lock(mu);
    if (n++ == 0) first = t;
    last = t;
    us.push_back((t - sent) * 1e-3);
  });
  const pid_t pid = spawn(args, env);
  waitpid(pid, nullptr, 0);
  std::this_thread::sleep_for(milliseconds(100));
  std::lock_guard lock(mu);
  const double rate = n > 1 ? (n - 1) / ((last - first) * 1e-9) : 0;
  std::printf(
      "%-34s samples %6zu  rate %6.1f Hz  latency p50 %6.0f us  p99 %6.0f us  max %7.0f us\n",
      label, us.size(), rate, pct(us, 0.5), pct(us, 0.99), pct(us, 1.0));
}

void throughput(const char* self, int domain, double seconds) {
  DdsWire wire(lo(domain));
  std::atomic<uint64_t> msgs{0}, bytes{0};
  std::mutex mu;
  std::vector<double> ms;
  wire.on_point_cloud(topic::kLivoxLidar, [&](const PointCloud2& c, int64_t t) {
    msgs++;
    bytes += c.data.size();
    std::lock_guard lock(mu);
    ms.push_back((t - (int64_t(c.stamp_sec) * 1'000'000'000 + c.stamp_nanosec)) * 1e-6);
  });
  const auto start = steady_clock::now();
  const pid_t pid =
      spawn({self, "--send-clouds", std::to_string(domain), std::to_string(seconds)}, nullptr);
  waitpid(pid, nullptr, 0);
  const double wall = duration<double>(steady_clock::now() - start).count() - 0.8;
  std::lock_guard lock(mu);
  std::printf(
      "%-34s %6.1f msgs/s  %6.2f Mpoints/s  %7.1f MB/s  latency p50 %5.2f ms  p99 %5.2f ms\n",
      "PointCloud2 20k pts Fast->Fast", msgs / wall, msgs * 20000.0 / wall / 1e6,
      bytes / wall / 1e6, pct(ms, 0.5), pct(ms, 0.99));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::strcmp(argv[1], "--send-states") == 0)
    return send_states(std::atoi(argv[2]), std::atof(argv[3]));
  if (argc == 4 && std::strcmp(argv[1], "--send-clouds") == 0)
    return send_clouds(std::atoi(argv[2]), std::atof(argv[3]));
  const double seconds = argc > 1 ? std::atof(argv[1]) : 6.0;
  const std::string self = argv[0];
  // CycloneDDS restricted to loopback with the configuration we ship.
  static std::string env = std::string("CYCLONEDDS_URI=file://") + OMNIDP_CYCLONE_CONFIG;
  latency("rt/lowstate 500 Hz Fast->Fast", 140,
          {self, "--send-states", "140", std::to_string(seconds)}, nullptr);
  latency("rt/lowstate 500 Hz Cyclone->Fast", 141,
          {OMNIDP_CYCLONE_PEER, "141", std::to_string(seconds), "--stamp"}, env.c_str());
  throughput(self.c_str(), 142, seconds / 2);
  return 0;
}
