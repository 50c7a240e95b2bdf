// Latency of the teleop pipeline, XR sample -> upper-body command on the wire, measured by a
// second DDS participant that observes rt/arm_sdk. Simulator, session and observer in one
// process, DDS over loopback. Two sources:
//   trace:  the bundled 72 Hz trace, a control step as each frame falls due (the session's way)
//   clock:  the same trace through the fixed 100 Hz loop (--step-on-clock-only): a frame waits
//           for the next tick (the peer the first row is compared with)
//   fresh:  an XR sample made at every step (the pipeline alone: IK, filter, publish, delivery)
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/session/teleop_session.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/xr/xr_trace.hpp"

using namespace omnidp;

namespace {
// The trace's frames, each one re-stamped "received now" at the moment the session asks.
class FreshSource final : public xr::XrSource {
 public:
  explicit FreshSource(xr::XrTrace t) : player_(std::move(t), omnidp::host_time_ns()) {}
  std::optional<xr::XrFrame> latest(int64_t now_ns) override {
    auto f = player_.latest(now_ns);
    if (f) f->t_ns = omnidp::host_time_ns();
    return f;
  }
  bool finished(int64_t now_ns) const override { return player_.finished(now_ns); }

 private:
  xr::XrTracePlayer player_;
};

void run(const char* name, xr::XrSource& source, int domain, bool step_on_xr_frame = true) {
  sim::SimOptions so;
  so.dds.domain_id = domain;
  so.lidar_udp = false;
  sim::SimRunner sim(so);
  std::atomic<bool> stop_sim{false};
  std::thread sim_thread([&] { sim.run(stop_sim); });

  std::mutex m;
  std::deque<int64_t> arrivals;  // observer receipt of each arm command, in order
  robot::RobotLinkOptions observer_options;
  observer_options.dds.domain_id = domain;
  observer_options.observe_commands = true;
  robot::RobotLink observer(observer_options);
  observer.on_command([&](const robot::ObservedCommand& c) {
    std::lock_guard lock(m);
    arrivals.push_back(c.t_ns);
  });

  session::SessionOptions opt;
  opt.link.dds.domain_id = domain;
  opt.step_on_xr_frame = step_on_xr_frame;
  session::TeleopSession s(opt, source, nullptr);
  std::vector<session::StepReport> steps;
  s.on_step([&](const session::StepReport& r) {
    std::lock_guard lock(m);
    steps.push_back(r);
  });
  std::atomic<bool> stop{false};
  s.run(stop);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop_sim = true;
  sim_thread.join();

  // The observer joins a moment after the session's writer: align on the last messages.
  const auto status = s.status();  // before taking `m`: no lock is held while calling out
  std::lock_guard lock(m);
  const size_t n = std::min(steps.size(), arrivals.size());
  std::vector<double> total, wire;
  for (size_t i = 0; i < n; ++i) {
    const auto& st = steps[steps.size() - n + i];
    const int64_t arrival = arrivals[arrivals.size() - n + i];
    if (!st.xr_fresh) continue;
    total.push_back((arrival - st.xr_t_ns) * 1e-6);
    wire.push_back((arrival - st.step_start_ns) * 1e-6);
  }
  auto pct = [](std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
  };
  std::printf(
      "%-6s  steps %5zu  XR sample -> on the wire: p50 %6.2f ms  p99 %6.2f ms  max %6.2f ms"
      "  | step start -> on the wire p50 %.2f ms  | IK p50 %.2f ms p99 %.2f ms  | loop %.1f Hz, "
      "%llu overruns, %llu steps on XR frames\n",
      name, total.size(), pct(total, 0.5), pct(total, 0.99), pct(total, 1.0), pct(wire, 0.5),
      status.latency.ik_p50, status.latency.ik_p99, status.latency.loop_hz_average,
      static_cast<unsigned long long>(status.overruns),
      static_cast<unsigned long long>(status.steps_on_xr_frame));
}
}  // namespace

int main() {
  std::printf(
      "teleop pipeline latency, a step per XR frame (100 Hz clock otherwise), simulator + "
      "observer on loopback DDS\n");
  xr::XrTracePlayer trace(xr::bundled_trace("pick-and-place"), omnidp::host_time_ns());
  run("trace", trace, 160);
  xr::XrTracePlayer clocked(xr::bundled_trace("pick-and-place"), omnidp::host_time_ns());
  run("clock", clocked, 162, false);
  FreshSource fresh(xr::bundled_trace("pick-and-place"));
  run("fresh", fresh, 161);
  return 0;
}
