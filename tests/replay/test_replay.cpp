// Replay against the simulator over real DDS: reproduces a recorded trajectory; stale state,
// limits and tracking errors behave as documented.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/recorder/wire_input.hpp"
#include "omnidp/replay/replay.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "recorder_loopback.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace std::chrono_literals;

namespace {
struct Sim {
  sim::SimRunner runner;
  std::atomic<bool> stop{false};
  std::atomic<int64_t> stopped_ns{-1};  // monotonic time its run returned (-1: still running)
  std::thread thread;
  Sim(int domain, double duration_s, uint16_t lidar_port = 0, uint16_t imu_port = 0)
      : runner(options(domain, duration_s, lidar_port, imu_port)) {
    thread = std::thread([this] {
      runner.run(stop);
      stopped_ns = omnidp::monotonic_ns();
    });
  }
  ~Sim() {
    stop = true;
    thread.join();
  }
  static sim::SimOptions options(int domain, double duration_s, uint16_t lidar_port,
                                 uint16_t imu_port) {
    sim::SimOptions so;
    so.dds.domain_id = domain;
    so.duration_s = duration_s;
    so.lidar_udp = lidar_port != 0;
    so.lidar_port = lidar_port;
    so.imu_port = imu_port;
    return so;
  }
};

recorder::WireRecorderOptions recorder_options(const std::filesystem::path& dir, int domain) {
  recorder::WireRecorderOptions ro = omnidp::test::loopback_recorder_options(dir, domain);
  ro.writer.sync_to_disk = false;
  return ro;
}

// A timeline that bends both elbows smoothly to 0.9 rad and back over `seconds`.
replay::Timeline elbow_timeline(double seconds, double elbow_max = 0.9) {
  replay::Timeline tl;
  for (int k = 0; k <= static_cast<int>(seconds * 100); ++k) {
    const double t = k / 100.0;
    std::array<double, robot::kNumUpperBody> q{};
    q[3] = q[10] = elbow_max * 0.5 * (1 - std::cos(2 * M_PI * t / seconds));
    tl.t_ns.push_back(static_cast<int64_t>(t * 1e9));
    tl.q.push_back(q);
    tl.loco.push_back({0, 0, 0, 0.74});
  }
  return tl;
}

replay::ReplayOptions fast_options() {
  replay::ReplayOptions o;
  o.filter.ramp_up_s = o.filter.ramp_down_s = 0.5;
  o.hold_s = 0.3;
  return o;
}
}  // namespace

TEST(Replay, ReproducesTheRecordedArmTrajectory) {
  const int domain = test::dds_domain();
  const int second_domain = test::dds_domain();
  test::TempDir dir;
  // 1. Record the simulator following a scripted elbow motion.
  std::filesystem::path original;
  {
    recorder::WireRecorder rec(recorder_options(dir.path() / "original", domain));
    Sim sim(domain, 0, rec.lidar_port(), rec.imu_port());
    robot::RobotLinkOptions lo;
    lo.dds.domain_id = domain;
    robot::RobotLink link(lo);
    ASSERT_TRUE(rec.wait_for_robot(5));
    rec.start_episode();
    std::atomic<bool> stop{false};
    const auto r = replay::run_replay(link, elbow_timeline(3.0), fast_options(), stop);
    ASSERT_TRUE(r.completed) << r.abort_reason;
    original = *rec.stop_episode(1);
  }
  // 2. Replay that episode on a fresh simulator, recording it again.
  const auto tl = replay::load_timeline(original, replay::ReplaySource::kRawCommand);
  EXPECT_GT(tl.t_ns.size(), 200u);
  std::filesystem::path replayed;
  replay::ReplayReport report;
  {
    recorder::WireRecorder rec(recorder_options(dir.path() / "replays", second_domain));
    Sim sim(second_domain, 0, rec.lidar_port(), rec.imu_port());
    robot::RobotLinkOptions lo;
    lo.dds.domain_id = second_domain;
    robot::RobotLink link(lo);
    ASSERT_TRUE(rec.wait_for_robot(5));
    rec.start_episode();
    std::atomic<bool> stop{false};
    report = replay::run_replay(link, tl, fast_options(), stop);
    replayed = *rec.stop_episode(-1);
  }
  ASSERT_TRUE(report.completed) << report.abort_reason;
  ASSERT_EQ(report.joints.size(), 28u);
  EXPECT_EQ(report.joints[3].name, "left_elbow_joint");
  EXPECT_LT(report.joints[3].rms_rad, 0.1);
  // 3. The elbow peaks at the same height in both recordings.
  auto peak_elbow = [](const std::filesystem::path& p) {
    dataset::EpisodeReader r(p);
    const auto q = r.read_doubles("/raw/proprio/q", 0, r.num_rows(dataset::Stream::kProprio));
    double peak = -1;
    for (size_t i = 0; i < q.size() / 43; ++i) peak = std::max(peak, q[i * 43 + 18]);
    return peak;
  };
  const double a = peak_elbow(original), b = peak_elbow(replayed);
  EXPECT_GT(a, 0.7);
  EXPECT_NEAR(a, b, 0.05);
}

TEST(Replay, StaleStateAbortsHoldsAndHandsBack) {
  const int domain = test::dds_domain();
  Sim sim(domain, 2.0);  // the simulator stops after 2 s: its state goes stale
  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  robot::RobotLink link(lo);
  std::atomic<bool> stop{false};
  const auto r = replay::run_replay(link, elbow_timeline(6.0), fast_options(), stop);
  const int64_t returned_ns = omnidp::monotonic_ns();
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.abort_reason.find("stale"), std::string::npos) << r.abort_reason;
  // It stopped because the simulator did, after it, before the 6 s timeline's end. (The
  // simulator's 2 s are simulated time: a slow build plays more of the timeline before they end.)
  const int64_t sim_stopped_ns = sim.stopped_ns;
  ASSERT_GE(sim_stopped_ns, 0) << "the replay gave up while the simulator still ran";
  EXPECT_GT(returned_ns, sim_stopped_ns);
  EXPECT_LT(r.played_s, 6.0);
}

TEST(Replay, ClampsTargetsBeyondTheLimitsAndAbortsOnTrackingError) {
  const int domain = test::dds_domain();
  Sim sim(domain, 0);
  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  robot::RobotLink link(lo);
  std::atomic<bool> stop{false};
  // Elbow targets up to 3 rad (limit 2.09): clamped, and the arm stays within the URDF range.
  auto o = fast_options();
  const auto r = replay::run_replay(link, elbow_timeline(2.0, 3.0), o, stop);
  EXPECT_TRUE(r.completed) << r.abort_reason;
  EXPECT_GT(r.clamped, 0u);
  // A tight tracking bound: a fast motion trips it and the replay stops early.
  o.max_tracking_error_rad = 0.02;
  o.tracking_error_time_s = 0.05;
  o.filter.arm_velocity_max = 10;
  const auto t = replay::run_replay(link, elbow_timeline(1.0, 1.5), o, stop);
  EXPECT_FALSE(t.completed);
  EXPECT_NE(t.abort_reason.find("tracking error"), std::string::npos) << t.abort_reason;
}

TEST(Replay, StopsWhenAnotherProgramCommandsTheArms) {
  const int domain = test::dds_domain();
  Sim sim(domain, 0);
  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  robot::RobotLink link(lo);
  std::atomic<bool> stop{false};
  std::unique_ptr<robot::DdsWire> other;
  std::jthread intruder([&] {  // joined on the way out, also if run_replay throws
    std::this_thread::sleep_for(1s);
    robot::DdsOptions o;
    o.domain_id = domain;
    other = std::make_unique<robot::DdsWire>(o);
    other->publish(robot::topic::kArmSdk, robot::LowCommand{});
  });
  const auto r = replay::run_replay(link, elbow_timeline(8.0), fast_options(), stop);
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.abort_reason.find("another program is commanding the robot (1 on rt/arm_sdk"),
            std::string::npos)
      << r.abort_reason;
  EXPECT_LT(r.played_s, 8.0);
}
