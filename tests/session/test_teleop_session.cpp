// The operator's session against the simulator over the real wire (DDS on loopback, Livox UDP).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/robot/loco_api.hpp"
#include "omnidp/session/teleop_session.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "recorder_loopback.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace std::chrono_literals;

namespace {
// No operator: the arms hold where they are.
class NoXr final : public xr::XrSource {
 public:
  std::optional<xr::XrFrame> latest(int64_t) override { return std::nullopt; }
  bool finished(int64_t) const override { return false; }
};

bool wait_for(const std::function<bool()>& done) { return test::wait_for(done, 10'000ms); }

// The operator's session on `domain`, not ending with its (never ending) source.
session::SessionOptions session_options(int domain) {
  session::SessionOptions s;
  s.link.dds.domain_id = domain;
  s.quit_when_source_ends = false;
  return s;
}

using test::Background;

// The simulator on `domain` without its LiDAR, stepping until the test ends.
struct Simulator {
  explicit Simulator(int domain) : runner(options(domain)) {}
  static sim::SimOptions options(int domain) {
    sim::SimOptions so;
    so.dds.domain_id = domain;
    so.lidar_udp = false;
    return so;
  }
  sim::SimRunner runner;
  Background thread{[this](const std::atomic<bool>& stop) { runner.run(stop); }};
};

// What the session said to the operator.
struct Messages : test::MessageLog {
  explicit Messages(session::TeleopSession& session) { session.on_message(sink()); }
};
}  // namespace

TEST(TeleopSession, AStartWhileTheLastEpisodeIsSavedFollowsWithoutBlockingTheLoop) {
  const int kDomain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = test::loopback_recorder_options(dir.path(), kDomain);
  ro.writer.sync_to_disk = false;
  recorder::WireRecorder rec(ro);

  sim::SimOptions so;
  so.dds.domain_id = kDomain;
  so.duration_s = 30;
  so.lidar_port = rec.lidar_port();
  so.imu_port = rec.imu_port();
  sim::SimRunner runner(so);
  Background sim_thread([&](const std::atomic<bool>& stop) { runner.run(stop); });

  NoXr xr;
  session::TeleopSession session(session_options(kDomain), xr, &rec);
  Messages messages(session);
  auto count = [&](const std::string& text) { return messages.count(text); };
  Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });

  session.post(session::Command::kStart);
  ASSERT_TRUE(wait_for([&] { return count("episode started") == 1; }));
  ASSERT_TRUE(wait_for([&] { return rec.stats().frames > 10; }));
  // Save and start in one control step: the start waits for the save, the loop does not.
  session.post(session::Command::kSaveSuccess);
  session.post(session::Command::kStart);
  ASSERT_TRUE(wait_for([&] { return count("episode started") == 2; }));
  EXPECT_EQ(count("still saving the previous episode"), 1);
  EXPECT_EQ(session.status().episodes_saved, 1);
  ASSERT_TRUE(wait_for([&] { return rec.stats().recording && rec.stats().frames > 2; }));
  session.post(session::Command::kSaveFailure);
  ASSERT_TRUE(wait_for([&] { return session.status().episodes_saved == 2; }));
  loop.join();
  sim_thread.join();

  const auto saved = session.saved();
  ASSERT_EQ(saved.size(), 2u);
  dataset::EpisodeReader first(saved[0]), second(saved[1]);
  EXPECT_EQ(first.attributes().success, 1);
  EXPECT_EQ(second.attributes().success, 0);
  EXPECT_GT(first.num_frames(), 10);
  EXPECT_GT(second.num_frames(), 2);
  EXPECT_GE(second.attributes().start_time_ns, first.attributes().end_time_ns);
}

// Two programs commanding the arms make them fight: the operator is told when another one
// appears and when it is gone; the session's own writer and the simulator do not count.
TEST(TeleopSession, WarnsWhileAnotherProgramCommandsTheArms) {
  const int kDomain = test::dds_domain();
  Simulator sim(kDomain);

  NoXr xr;
  session::TeleopSession session(session_options(kDomain), xr, nullptr);
  Messages messages(session);
  auto said = [&](const std::string& text) { return messages.count(text) > 0; };
  Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });
  ASSERT_TRUE(wait_for([&] { return session.status().steps > 20; }));
  // Our own writer on rt/arm_sdk (the simulator's participant discovers it, ours must not count
  // it).
  robot::UpperBodyCommand idle;
  idle.arm_sdk_weight = 0;  // the robot's own controller keeps the arms
  ASSERT_TRUE(session.link().send(idle));
  // At least two writer checks (one every 0.5 s of loop time) after that.
  const uint64_t steps = session.status().steps;
  ASSERT_TRUE(wait_for([&] { return session.status().steps > steps + 120; }));
  EXPECT_FALSE(said("another program")) << "the session counted its own writer";
  EXPECT_EQ(session.status().other_command_writers, 0);
  {
    robot::DdsOptions o;
    o.domain_id = kDomain;
    robot::DdsWire other(o);
    other.publish(robot::topic::kArmSdk, robot::LowCommand{});
    ASSERT_TRUE(wait_for(
        [&] { return said("another program is commanding the robot (1 on rt/arm_sdk)"); }));
    EXPECT_EQ(session.status().other_command_writers, 1);
  }
  ASSERT_TRUE(wait_for([&] { return said("the other program commanding the robot is gone"); }));
  EXPECT_EQ(session.status().other_command_writers, 0);
  loop.join();
  sim.thread.join();
}

namespace {
// An operator holding the left grip (the dead-man) with the left stick pushed forward while
// `walking`, hands resting otherwise; a fresh frame at every ask.
class StickOperator final : public xr::XrSource {
 public:
  std::atomic<bool> walking{false};
  std::optional<xr::XrFrame> latest(int64_t now_ns) override {
    xr::XrFrame f;
    f.t_ns = now_ns;
    f.world_T_head.valid = true;
    f.world_T_head.position = {0, 1.6, 0};
    for (int a = 0; a < 2; ++a) {
      xr::XrController& c = a == 0 ? f.left : f.right;
      c.head_T_controller.valid = true;
      c.head_T_controller.position = {a == 0 ? -0.2 : 0.2, -0.35, -0.3};
    }
    f.left.grip = walking ? 1.0 : 0.0;
    f.left.stick = {0, walking ? 1.0 : 0.0};
    return f;
  }
  bool finished(int64_t) const override { return false; }
};
}  // namespace

// Walking from teleop on a G1 goes through its own locomotion service (rt/api/sport): the
// simulator serves it as the robot does, the pelvis walks, and releasing the dead-man sends a
// zero velocity with the very next request.
TEST(TeleopSession, WalksThroughTheLocoServiceAndStopsAtOnceOnRelease) {
  const int kDomain = test::dds_domain();
  Simulator sim(kDomain);
  robot::DdsOptions oo;
  oo.domain_id = kDomain;
  oo.iface = "lo";
  robot::DdsWire observer(oo);
  std::mutex mu;
  std::vector<std::array<double, 3>> requests;  // SetVelocity as sent
  observer.on_api_request(robot::topic::kSportRequest, [&](const robot::ApiRequest& r, int64_t) {
    if (r.api_id != 7105) return;
    const auto p = robot::loco::parse_velocity_parameter(r.parameter);
    ASSERT_TRUE(p) << r.parameter;
    std::lock_guard lock(mu);
    requests.push_back(p->velocity);
  });
  StickOperator op;
  session::TeleopSession session(session_options(kDomain), op, nullptr);
  Messages messages(session);
  Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });
  ASSERT_TRUE(wait_for([&] { return session.status().steps > 10; }));
  EXPECT_EQ(messages.count("locomotion service"), 0) << "the simulator's service answers";
  op.walking = true;
  ASSERT_TRUE(wait_for([&] { return sim.runner.base_pose()[0] > 0.3; }));
  size_t before_release;
  {
    std::lock_guard lock(mu);
    before_release = requests.size();
    ASSERT_GT(before_release, 3u);
    EXPECT_GT(requests.back()[0], 0.2);
  }
  op.walking = false;
  ASSERT_TRUE(wait_for([&] {
    std::lock_guard lock(mu);
    return requests.size() > before_release + 2;
  }));
  const double x_stop = sim.runner.base_pose()[0];
  loop.join();
  std::lock_guard lock(mu);
  // The first request after the release and every one after it: zero.
  for (size_t k = before_release + 1; k < requests.size(); ++k)
    if (requests[k] == std::array<double, 3>{0, 0, 0}) {
      for (size_t m = k; m < requests.size(); ++m)
        EXPECT_EQ(requests[m], (std::array<double, 3>{0, 0, 0})) << "request " << m;
      break;
    }
  EXPECT_EQ(requests[before_release + 1], (std::array<double, 3>{0, 0, 0}))
      << "the release did not send a zero velocity with its next request";
  EXPECT_NEAR(sim.runner.base_pose()[0], x_stop, 1e-9)
      << "the pelvis still moves after the zero velocity";
}

namespace {
// Frames the test hands over one at a time; a session waiting for one wakes as it comes.
class PushedFrames final : public xr::XrSource {
 public:
  void push(const xr::XrFrame& f) {
    {
      std::lock_guard lock(mu_);
      latest_ = f;
    }
    cv_.notify_all();
  }
  std::optional<xr::XrFrame> latest(int64_t) override {
    std::lock_guard lock(mu_);
    return latest_;
  }
  bool finished(int64_t) const override { return false; }
  bool wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns) override {
    std::unique_lock lock(mu_);
    return cv_.wait_until(
        lock, std::chrono::steady_clock::time_point{std::chrono::nanoseconds(deadline_mono_ns)},
        [&] { return latest_ && latest_->t_ns > after_t_ns; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<xr::XrFrame> latest_;
};
}  // namespace

// A control step runs as each XR frame arrives, not at the clock's next tick; with no frame the
// clock steps. The clock here is slow (10 Hz) and waits a whole second after a frame: a fixed
// rate loop would have run every step below on its tick.
TEST(TeleopSession, StepsAsEachXrFrameArrivesAndOnTheClockOtherwise) {
  const int kDomain = test::dds_domain();
  Simulator sim(kDomain);

  PushedFrames xr;
  auto options = session_options(kDomain);
  options.rate_hz = 10;
  options.xr_frame_wait_s = 1.0;
  session::TeleopSession session(options, xr, nullptr);
  std::mutex mu;
  std::vector<session::StepReport> reports;
  session.on_step([&](const session::StepReport& r) {
    std::lock_guard lock(mu);
    reports.push_back(r);
  });
  auto reports_now = [&] {
    std::lock_guard lock(mu);
    return reports;
  };
  Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });
  // No frame yet: the clock steps.
  ASSERT_TRUE(wait_for([&] { return reports_now().size() >= 3; }));
  for (const auto& r : reports_now()) EXPECT_FALSE(r.on_xr_frame);

  const size_t before = reports_now().size();
  constexpr int kFrames = 20;
  for (int k = 0; k < kFrames; ++k) {
    xr::XrFrame f;
    f.t_ns = host_time_ns();
    xr.push(f);
    ASSERT_TRUE(wait_for([&] {
      const auto r = reports_now();
      return !r.empty() && r.back().xr_t_ns == f.t_ns;
    })) << "frame "
        << k << " steered no step";
  }
  auto during = reports_now();
  during.erase(during.begin(), during.begin() + static_cast<long>(before));
  // The steps that used the frames ran as they arrived, one step per frame (a clock step
  // between them would have used a frame twice).
  int on_frame = 0;
  for (const auto& r : during) on_frame += r.on_xr_frame;
  EXPECT_GE(on_frame, kFrames - 1);  // the first may meet a clock step already under way
  EXPECT_LE(during.size(), static_cast<size_t>(kFrames + 1));
  EXPECT_GE(session.status().steps_on_xr_frame, static_cast<uint64_t>(on_frame));
  // The frames stop: after xr_frame_wait_s the clock steps again.
  const size_t after_frames = reports_now().size();
  ASSERT_TRUE(wait_for([&] { return reports_now().size() >= after_frames + 2; }));
  EXPECT_FALSE(reports_now().back().on_xr_frame);
  loop.join();
  sim.thread.join();
}
