// inference::PolicyRunner against the simulator over real DDS: a tiny policy (the fuzz seed's
// sizes, tests/fuzz/make_policy_seed.py) closes the loop on frames pushed at the LiDAR rate;
// frames that stop or never come abort the run, and the arms are handed back.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/inference/policy_runner.hpp"
#include "omnidp/sim/embedded_sim.hpp"
#include "test_support.hpp"

using namespace omnidp;

namespace {

sim::SimOptions sim_options(int domain) {
  sim::SimOptions so;
  so.dds.domain_id = domain;
  so.lidar_udp = false;  // frames come from the test
  return so;
}

inference::PolicyRunnerOptions runner_options(double duration_s) {
  inference::PolicyRunnerOptions o;
  o.duration_s = duration_s;
  o.replay.filter.ramp_up_s = o.replay.filter.ramp_down_s = 0.3;
  o.replay.max_tracking_error_rad = 3.0;  // an untrained policy: judged on the loop, not the task
  return o;
}

// Pushes a random frame of `points` points every 100 ms (the LiDAR's rate) for `seconds`.
class FrameFeeder {
 public:
  FrameFeeder(inference::PolicyRunner& runner, int points, double seconds)
      : thread_([this, &runner, points, seconds] {
          std::mt19937 rng(7);
          std::uniform_real_distribution<float> u(-0.5f, 0.5f);
          std::vector<float> xyz(static_cast<size_t>(points) * 3);
          const auto end =
              std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
          auto next = std::chrono::steady_clock::now();
          while (!done_ && std::chrono::steady_clock::now() < end) {
            for (float& v : xyz) v = u(rng);
            runner.push_frame(host_time_ns(), xyz);
            next += std::chrono::milliseconds(100);
            std::this_thread::sleep_until(next);  // the frame period, not an ordering of events
          }
        }) {}
  ~FrameFeeder() {
    done_ = true;
    thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

const inference::Policy& tiny_policy() {
  static const inference::Policy p = inference::Policy::load(OMNIDP_TINY_POLICY);
  return p;
}

// The embedded simulator and a link to it on a domain of their own.
struct SimAndLink {
  int domain = test::dds_domain();
  sim::EmbeddedSim sim{sim_options(domain)};
  robot::RobotLink link{link_options(domain)};
  static robot::RobotLinkOptions link_options(int domain) {
    robot::RobotLinkOptions lo;
    lo.dds.domain_id = domain;
    return lo;
  }
};

}  // namespace

TEST(PolicyRunner, ClosesTheLoopOnTheSimulator) {
  SimAndLink rig;
  auto& sim = rig.sim;
  auto& link = rig.link;
  inference::PolicyRunner runner(tiny_policy(), link, runner_options(1.5));
  FrameFeeder feed(runner, tiny_policy().config().points, 30);
  const std::atomic<bool> stop{false};
  const auto r = runner.run(stop);
  EXPECT_TRUE(r.replay.completed) << r.replay.abort_reason;
  EXPECT_GE(r.replay.played_s, 1.5);
  EXPECT_GT(r.replay.commands_sent, 100u);
  EXPECT_GE(r.step_ms.size(), 5u);  // a chunk per frame, 10 Hz
  EXPECT_GE(r.frames, r.step_ms.size());
  EXPECT_FALSE(sim.error());
}

// A policy with loco columns (pinned outputs: vx 0.2 m/s, dyaw 0.3 rad/s, height 0.76 m,
// commanded) walks the simulator through its locomotion service and lowers it from its own
// 0.793 m.
TEST(PolicyRunner, APolicyWithLocoColumnsWalksAndSetsTheHeight) {
  SimAndLink rig;
  auto& sim = rig.sim;
  auto& link = rig.link;
  const auto walking = inference::Policy::load(OMNIDP_WALKING_POLICY);
  ASSERT_TRUE(walking.config().action_loco);
  const auto start = sim.runner().base_pose();
  inference::PolicyRunner runner(walking, link, runner_options(2.0));
  FrameFeeder feed(runner, walking.config().points, 30);
  const std::atomic<bool> stop{false};
  const auto r = runner.run(stop);
  ASSERT_TRUE(r.replay.completed) << r.replay.abort_reason;
  const auto end = sim.runner().base_pose();
  std::printf("pelvis from (%.3f, %.3f, %.3f m, %.3f rad) to (%.3f, %.3f, %.3f m, %.3f rad)\n",
              start[0], start[1], start[2], start[3], end[0], end[1], end[2], end[3]);
  EXPECT_NEAR(start[2], 0.793, 1e-3);
  EXPECT_NEAR(end[2], 0.76, 2e-3);  // the first height sent at once, not taken for the robot's
  EXPECT_GT(std::hypot(end[0] - start[0], end[1] - start[1]), 0.1);  // 2 s at 0.2 m/s
  EXPECT_GT(end[3] - start[3], 0.1);                                 // and 0.3 rad/s
  EXPECT_FALSE(sim.error());
}

TEST(PolicyRunner, AbortsWhenTheFramesStop) {
  SimAndLink rig;
  auto& link = rig.link;
  auto o = runner_options(20);
  o.chunk_timeout_s = 0.5;
  inference::PolicyRunner runner(tiny_policy(), link, o);
  FrameFeeder feed(runner, tiny_policy().config().points, 1.5);
  const std::atomic<bool> stop{false};
  const auto r = runner.run(stop);
  EXPECT_FALSE(r.replay.completed);
  EXPECT_NE(r.replay.abort_reason.find("no new action chunk for 0.5 s"), std::string::npos)
      << r.replay.abort_reason;
  EXPECT_GE(r.step_ms.size(), 1u);
}

TEST(PolicyRunner, AbortsWhenNoFrameEverComes) {
  SimAndLink rig;
  auto& link = rig.link;
  auto o = runner_options(20);
  o.first_chunk_s = 0.5;
  inference::PolicyRunner runner(tiny_policy(), link, o);
  const std::atomic<bool> stop{false};
  const auto r = runner.run(stop);
  EXPECT_FALSE(r.replay.completed);
  EXPECT_NE(r.replay.abort_reason.find("no action chunk within 0.5 s"), std::string::npos)
      << r.replay.abort_reason;
  EXPECT_TRUE(r.step_ms.empty());
}

TEST(PolicyRunner, RefusesFramesWithTooFewPointsAndBadOptions) {
  const int domain = test::dds_domain();
  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  robot::RobotLink link(lo);
  inference::PolicyRunner runner(tiny_policy(), link, runner_options(1));
  std::vector<float> few(3 * (tiny_policy().config().points - 1));
  EXPECT_THROW(runner.push_frame(host_time_ns(), few), std::invalid_argument);
  auto o = runner_options(1);
  o.execute_steps = 0;
  EXPECT_THROW(inference::PolicyRunner(tiny_policy(), link, o), std::invalid_argument);
}
