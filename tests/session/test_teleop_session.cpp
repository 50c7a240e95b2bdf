// The operator's session against the simulator over the real wire (DDS on loopback, Livox UDP).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/robot/dds_wire.hpp"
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
  std::optional<teleop::XrFrame> latest(int64_t) override { return std::nullopt; }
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

// Runs `f(stop)` on a thread; stops and joins it when it goes out of scope, also when an
// ASSERT leaves the test early.
class Background {
 public:
  explicit Background(std::function<void(const std::atomic<bool>&)> f) : thread_([this, f] { f(stop_); }) {}
  ~Background() { join(); }
  void join() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// What the session said to the operator.
class Messages {
 public:
  explicit Messages(session::TeleopSession& session) {
    session.on_message([this](const std::string& m) {
      std::lock_guard lock(mu_);
      said_.push_back(m);
    });
  }
  int count(const std::string& text) const {
    std::lock_guard lock(mu_);
    int n = 0;
    for (const auto& m : said_) n += m.find(text) != std::string::npos;
    return n;
  }

 private:
  mutable std::mutex mu_;
  std::vector<std::string> said_;
};
}  // namespace

TEST(TeleopSession, AStartWhileTheLastEpisodeIsSavedFollowsWithoutBlockingTheLoop) {
  constexpr int kDomain = 175;
  test::TempDir dir;
  recorder::RecorderOptions ro = test::loopback_recorder_options(dir.path(), kDomain);
  ro.writer.sync_to_disk = false;
  recorder::Recorder rec(ro);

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
  std::this_thread::sleep_for(1500ms);
  // Save and start in one control step: the start waits for the save, the loop does not.
  session.post(session::Command::kSaveSuccess);
  session.post(session::Command::kStart);
  ASSERT_TRUE(wait_for([&] { return count("episode started") == 2; }));
  EXPECT_EQ(count("still saving the previous episode"), 1);
  EXPECT_EQ(session.status().episodes_saved, 1);
  std::this_thread::sleep_for(500ms);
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
  constexpr int kDomain = 176;
  sim::SimOptions so;
  so.dds.domain_id = kDomain;
  so.lidar_udp = false;
  sim::SimRunner runner(so);
  Background sim_thread([&](const std::atomic<bool>& stop) { runner.run(stop); });

  NoXr xr;
  session::TeleopSession session(session_options(kDomain), xr, nullptr);
  Messages messages(session);
  auto said = [&](const std::string& text) { return messages.count(text) > 0; };
  Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });
  ASSERT_TRUE(wait_for([&] { return session.status().steps > 20; }));
  // Our own writer on rt/arm_sdk (the simulator's participant discovers it, ours must not count it).
  ASSERT_TRUE(session.link().wire().publish(robot::topic::kArmSdk, robot::LowCommand{}));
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
    ASSERT_TRUE(wait_for([&] { return said("another program is commanding the robot (1 on rt/arm_sdk)"); }));
    EXPECT_EQ(session.status().other_command_writers, 1);
  }
  ASSERT_TRUE(wait_for([&] { return said("the other program commanding the robot is gone"); }));
  EXPECT_EQ(session.status().other_command_writers, 0);
  loop.join();
  sim_thread.join();
}
