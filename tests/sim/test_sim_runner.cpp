// The simulator end to end on loopback: a DDS client commands a joint and watches it converge;
// the MID-360 arrives as real Livox UDP packets and assembles into frames of the scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace std::chrono_literals;

TEST(SimRunner, ADdsClientCommandsAJointAndTheLidarStreams) {
  const int domain = test::dds_domain();
  std::mutex mu;
  std::vector<lidar::HostFrame> frames;
  lidar::LivoxUdpOptions lo;
  lo.bind_address = "127.0.0.1";
  lo.point_port = 0;
  lo.imu_port = 0;
  std::atomic<int> imu_packets{0};
  lidar::LivoxUdpSource source(
      lo,
      [&](lidar::HostFrame&& f) {
        std::lock_guard lock(mu);
        frames.push_back(std::move(f));
      },
      [&](const lidar::LivoxImuSample&, int64_t) { ++imu_packets; });

  sim::SimOptions so;
  so.dds.domain_id = domain;
  so.duration_s = 3.0;
  so.lidar_port = source.point_port();
  so.imu_port = source.imu_port();
  sim::SimRunner runner(so);
  std::atomic<bool> stop{false};
  sim::SimStats stats;
  std::thread sim_thread([&] { stats = runner.run(stop); });

  robot::RobotLinkOptions ro;
  ro.dds.domain_id = domain;
  robot::RobotLink link(ro);
  const int elbow = 18;  // left_elbow_joint
  double final_q = 0;
  for (int k = 0; k < 125; ++k) {  // 2.5 s at 50 Hz
    if (auto s = link.state()) {
      robot::UpperBodyCommand c;
      for (int i = 0; i < robot::kNumUpperBody; ++i) {
        c.q[i] = s->q[15 + i];  // hold everything else where it is
        c.kp[i] = 80;
        c.kd[i] = 3;
      }
      c.q[elbow - 15] = -0.4;  // forearm up, clear of the table
      link.send(c);
      final_q = s->q[elbow];
    }
    std::this_thread::sleep_for(20ms);
  }
  sim_thread.join();
  source.stop();
  EXPECT_NEAR(final_q, -0.4, 0.06);
  EXPECT_EQ(link.state()->mode_machine, 5);
  EXPECT_GT(stats.commands, 50u);
  EXPECT_NEAR(static_cast<double>(stats.lowstates), 1500, 2);  // 500 Hz for 3 s
  std::lock_guard lock(mu);
  ASSERT_GE(frames.size(), 20u);
  EXPECT_GT(imu_packets.load(), 400);
  const auto& f = frames[10].frame;
  EXPECT_NEAR(static_cast<double>(f.points.size()), 20000, 500);
  std::mt19937_64 rng(1);
  const auto prepared = lidar::prepare_frame(f.points.xyz, {}, rng);
  EXPECT_GT(prepared.num_cropped_points, 1000);  // the table lies within 1.3 m of the head
  EXPECT_EQ(prepared.xyz.size(), 4096u * 3);
}

// rt/lowcmd for the ankles' A/B motors (mode_pr 1) cannot be applied to pitch/roll joints: the
// simulator refuses such messages whole and counts them; the same command with mode_pr 0 moves.
TEST(SimRunner, RefusesLowCmdForAnkleMotorsAndCountsIt) {
  const int domain = test::dds_domain();
  sim::SimOptions so;
  so.dds.domain_id = domain;
  sim::SimRunner runner(so);
  std::atomic<bool> stop{false};
  sim::SimStats stats;
  std::thread sim_thread([&] { stats = runner.run(stop); });
  robot::DdsWire wire([domain] {
    robot::DdsOptions o;
    o.domain_id = domain;
    return o;
  }());
  std::atomic<double> knee{0};
  std::atomic<bool> heard{false};
  wire.on_low_state(robot::topic::kLowState, [&](const robot::LowState& s, int64_t) {
    knee = s.motor_state[3].q;  // left knee
    heard = true;
  });
  const auto until = [](auto cond, std::chrono::milliseconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (!cond() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
    return cond();
  };
  ASSERT_TRUE(until([&] { return heard.load(); }, 5000ms));
  robot::LowCommand c;
  c.mode_pr = 1;
  c.motor_cmd[3].mode = 1;
  c.motor_cmd[3].q = 0.8f;
  c.motor_cmd[3].kp = 100;
  c.motor_cmd[3].kd = 3;
  const double before = knee;
  for (int k = 0; k < 50; ++k) {
    wire.publish(robot::topic::kLowCmd, c);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_NEAR(knee.load(), before, 0.02) << "a mode_pr 1 command moved the knee";
  c.mode_pr = 0;
  EXPECT_TRUE(until(
      [&] {
        wire.publish(robot::topic::kLowCmd, c);
        return std::abs(knee.load() - 0.8) < 0.05;
      },
      5000ms))
      << "the mode_pr 0 command did not move the knee: " << knee.load();
  stop = true;
  sim_thread.join();
  EXPECT_GT(stats.lowcmd_refused_mode_pr, 20u);
}

// A stall of the simulator (here its progress callback holds the loop for 0.6 s, the fault) is
// given up, not caught up: the simulated time falls behind the host's by the stall and stays
// there, counted, rather than stepping flat out (rt/lowstate at several times 500 Hz) until it
// has caught up. The LiDAR's clock runs on through it, as a real sensor's does: its frames keep
// the same offset to the host's clock before and after.
TEST(SimRunner, AStallIsGivenUpNotCaughtUpInABurst) {
  std::mutex mu;
  std::vector<std::pair<int64_t, uint64_t>> frames;  // received (host ns), last point (sensor ns)
  lidar::LivoxUdpOptions lo;
  lo.bind_address = "127.0.0.1";
  lo.point_port = 0;
  lo.imu_port = 0;
  lidar::LivoxUdpSource source(lo, [&](lidar::HostFrame&& f) {
    std::lock_guard lock(mu);
    frames.emplace_back(omnidp::host_time_ns(), f.frame.last_point_ns);
  });
  sim::SimOptions so;
  so.dds.domain_id = test::dds_domain();
  so.duration_s = 2.5;
  so.lidar_port = source.point_port();
  so.imu_port = source.imu_port();
  sim::SimRunner runner(so);
  std::atomic<bool> stop{false};
  int calls = 0;
  const auto stall = 600ms;
  const sim::SimStats st = runner.run(stop, [&](const sim::SimStats&) {
    if (calls++ == 0) std::this_thread::sleep_for(stall);  // the fault: the loop stands still
  });
  source.stop();
  std::printf("simulated %.3f s in %.3f s; gave up %.3f s in %llu resyncs\n", st.sim_time_s,
              st.wall_time_s, st.lag_given_up_s, static_cast<unsigned long long>(st.lag_resyncs));
  ASSERT_GE(calls, 1);
  EXPECT_GE(st.lag_resyncs, 1u);
  EXPECT_GE(st.lag_given_up_s, 0.6 - so.max_lag_s);
  // What was not caught up is what was given up: the run ends at most the lag it may hold
  // (max_lag_s, and a step's work) behind its schedule.
  EXPECT_NEAR(st.wall_time_s - st.sim_time_s, st.lag_given_up_s, so.max_lag_s + 0.05);
  std::lock_guard lock(mu);
  ASSERT_GE(frames.size(), 15u);
  int64_t least_ns = INT64_MAX;  // host minus sensor: transit and assembly, at its least
  for (const auto& [host_ns, sensor_ns] : frames)
    least_ns = std::min(least_ns, host_ns - static_cast<int64_t>(sensor_ns));
  // The frames still open when the loop stood still (the one it was filling, and the one just
  // ended if the assembler was still waiting for its late points) complete only with the first
  // packet after it, late by the stall. Caught up, every frame of the burst's first 0.3 s of
  // simulated time (three or more) would arrive over 0.3 s late as well.
  int late = 0;
  for (const auto& [host_ns, sensor_ns] : frames)
    if (host_ns - static_cast<int64_t>(sensor_ns) - least_ns > 300'000'000) ++late;
  EXPECT_LE(late, 2) << "frames arriving more than 0.3 s later than their sensor time says";
}

// A snapshot keeps the robot's greatest push on the fixed scene over every step so far, and the
// first step its trunk or legs touched it: a reader that looks less often misses nothing.
TEST(SimRunner, SnapshotsKeepTheGreatestSceneContactSinceTheStart) {
  for (const bool bench : {false, true}) {
    sim::SimOptions so;
    so.dds.domain_id = test::dds_domain();
    so.lidar_udp = false;
    so.speed = 0;
    so.duration_s = 0.2;
    // A bench through the shins from the first step, or nothing.
    so.world.scene_xml =
        std::string("<scene><geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>") +
        (bench ? "<geom name=\"bench\" type=\"box\" pos=\"0.05 0 0.25\" size=\"0.03 0.4 0.05\"/>"
               : "") +
        "</scene>";
    sim::SimRunner runner(so);
    std::atomic<bool> stop{false};
    runner.run(stop);
    const auto snap = runner.snapshot();
    SCOPED_TRACE(bench ? "bench" : "no bench");
    ASSERT_TRUE(std::isfinite(snap.scene_contact_max.trunk_legs_n));
    if (bench) {
      EXPECT_GT(snap.scene_contact_max.trunk_legs_n, 0);
      EXPECT_NEAR(snap.body_scene_first_touch_s, so.world.timestep_s, 1e-9);  // the first step
      // Where: the bench, by a body of the legs (it stands at shin height).
      EXPECT_EQ(snap.body_scene_first_touch.scene_geom, "bench");
      EXPECT_EQ(snap.scene_contact_max.trunk_legs_hardest.scene_geom, "bench");
      for (const auto& body : {snap.body_scene_first_touch.robot_body,
                               snap.scene_contact_max.trunk_legs_hardest.robot_body})
        EXPECT_NE(body.find("knee"), std::string::npos) << body;
      std::printf("the bench through the shins: first %s, hardest %s (%.0f N)\n",
                  snap.body_scene_first_touch.robot_body.c_str(),
                  snap.scene_contact_max.trunk_legs_hardest.robot_body.c_str(),
                  snap.scene_contact_max.trunk_legs_n);
    } else {
      EXPECT_EQ(snap.scene_contact_max.trunk_legs_n, 0);
      EXPECT_EQ(snap.scene_contact_max.arms_hands_n, 0);
      EXPECT_TRUE(std::isnan(snap.body_scene_first_touch_s));
      EXPECT_TRUE(snap.body_scene_first_touch.empty());
      EXPECT_TRUE(snap.scene_contact_max.trunk_legs_hardest.empty());
    }
  }
}
