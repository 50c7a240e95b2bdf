// RobotLink against a robot played by a second participant (Fast DDS on loopback).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/robot/crc.hpp"
#include "omnidp/robot/link_check.hpp"
#include "omnidp/robot/net_interfaces.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "robot_test_util.hpp"
#include "test_support.hpp"

using namespace omnidp::robot;
using namespace omnidp::test;
using namespace std::chrono_literals;

namespace {

// Publishes rt/lowstate at 500 Hz and both hand states at 100 Hz until stopped.
class FakeRobot {
 public:
  explicit FakeRobot(int domain) : wire_(loopback_options(domain)) {
    thread_ = std::thread([this] {
      uint32_t tick = 0;
      // An absolute schedule: a late wake-up under load is caught up, so the mean stays ~500 Hz.
      auto next = std::chrono::steady_clock::now();
      while (!stop_) {
        LowState s;
        s.tick = tick;
        s.mode_machine = 5;
        for (int i = 0; i < kBodyJoints; ++i) s.motor_state[i].q = 0.01f * i;
        s.imu_state.quaternion = {1, 0, 0, 0};
        wire_.publish(topic::kLowState, s);
        if (tick % 5 == 0) {
          for (int h = 0; h < 2; ++h) {
            HandState hs;
            hs.motor_state.resize(7);
            for (int i = 0; i < 7; ++i) hs.motor_state[i].q = (h ? -0.1f : 0.1f) * (i + 1);
            wire_.publish(h ? topic::kRightHandState : topic::kLeftHandState, hs);
          }
        }
        ++tick;
        published_.store(tick);
        next += 2ms;
        // Catch up short stalls only: a long one would end in a burst that DDS history trims.
        if (const auto now = std::chrono::steady_clock::now(); next < now - 20ms) next = now;
        std::this_thread::sleep_until(next);
      }
    });
  }
  ~FakeRobot() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  DdsWire& wire() { return wire_; }
  uint32_t published() const { return published_.load(); }

 private:
  DdsWire wire_;
  std::atomic<uint32_t> published_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

using omnidp::test::wait_for;

}  // namespace

TEST(RobotLink, AssemblesThe43JointStateAndTracksStaleness) {
  const int domain = dds_domain();
  FakeRobot robot(domain);
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  RobotLink link(o);
  std::atomic<int> callbacks{0};
  link.on_state([&](const RobotState&) { ++callbacks; });
  // The callback was set after the link began to listen: the first states may predate it.
  ASSERT_TRUE(wait_for([&] {
    auto s = link.state();
    return s && s->left_hand_t_ns && s->right_hand_t_ns &&
           !link.staleness(omnidp::host_time_ns()).any() && callbacks.load() > 0;
  }));
  const RobotState s = *link.state();
  EXPECT_FLOAT_EQ(s.q[28], 0.28f);
  EXPECT_FLOAT_EQ(s.q[29], 0.1f);
  EXPECT_FLOAT_EQ(s.q[35], 0.7f);
  EXPECT_FLOAT_EQ(s.q[42], -0.7f);
  EXPECT_EQ(s.mode_machine, 5);
  EXPECT_GT(callbacks.load(), 0);
  robot.stop();
  // Silence makes both stale (after stale_after_ns, 100 ms).
  EXPECT_TRUE(wait_for([&] {
    const Staleness st = link.staleness(omnidp::host_time_ns());
    return st.body && st.left_hand && st.right_hand;
  }));
}

// wait_for_state: the one wait for the robot of the session, replay and run-policy.
TEST(RobotLink, WaitsForAFreshStateAndNamesTopicAndDomainWhenNoneComes) {
  const int domain = dds_domain();
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  RobotLink link(o);
  std::atomic<bool> stop{false};
  try {
    link.wait_for_state(0.2, 100'000'000, stop);
    ADD_FAILURE() << "a state without a robot";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no robot state (rt/lowstate) on DDS domain " + std::to_string(domain) +
                        " within 0.2 s"),
              std::string::npos)
        << what;
  }
  stop = true;
  EXPECT_FALSE(link.wait_for_state(60.0, 100'000'000, stop));  // at once, not after 60 s
  stop = false;
  FakeRobot robot(domain);
  const auto s = link.wait_for_state(30.0, 100'000'000, stop);
  ASSERT_TRUE(s);
  EXPECT_LE(omnidp::host_time_ns() - s->t_ns, 1'000'000'000);
  EXPECT_FLOAT_EQ(s->q[28], 0.28f);
  robot.stop();
  // The robot is gone: its last state gets old and no longer counts as fresh.
  ASSERT_TRUE(wait_for([&] {
    auto last = link.state();
    return last && omnidp::host_time_ns() - last->t_ns > 100'000'000;
  }));
  try {
    link.wait_for_state(0.1, 100'000'000, stop);
    ADD_FAILURE() << "a stale state counted as fresh";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no fresh robot state"), std::string::npos) << e.what();
  }
}

TEST(RobotLink, SendsArmSdkAndHandTargetsWithCrcAndBlendWeight) {
  const int domain = dds_domain();
  FakeRobot robot(domain);
  std::mutex mu;
  std::vector<LowCommand> arm;
  std::vector<HandCommand> left;
  robot.wire().on_low_command(topic::kArmSdk, [&](const LowCommand& c, int64_t) {
    std::lock_guard lock(mu);
    arm.push_back(c);
  });
  robot.wire().on_hand_command(topic::kLeftHandCmd, [&](const HandCommand& c, int64_t) {
    std::lock_guard lock(mu);
    left.push_back(c);
  });
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  RobotLink link(o);
  ASSERT_TRUE(wait_for([&] { return link.state().has_value(); }));
  UpperBodyCommand c;
  for (int i = 0; i < kNumUpperBody; ++i) {
    c.q[i] = 0.01 * i;
    c.kp[i] = 40;
    c.kd[i] = 1;
  }
  c.arm_sdk_weight = 0.5;
  ASSERT_TRUE(wait_for([&] {
    link.send(c);
    std::lock_guard lock(mu);
    return !arm.empty() && !left.empty();
  }));
  std::lock_guard lock(mu);
  const LowCommand& got = arm.back();
  EXPECT_EQ(got.crc, compute_crc(got));
  EXPECT_EQ(got.mode_machine, 5);  // copied from the robot's state
  EXPECT_FLOAT_EQ(got.motor_cmd[15].q, 0.0f);
  EXPECT_FLOAT_EQ(got.motor_cmd[28].q, 0.13f);
  EXPECT_EQ(got.motor_cmd[28].mode, 1);
  EXPECT_EQ(got.motor_cmd[3].mode, 0);  // legs untouched
  // The waist (applied by the G1 from rt/arm_sdk too) held where it was measured, stiff.
  for (int j = 12; j <= 14; ++j) {
    EXPECT_EQ(got.motor_cmd[j].mode, 1);
    EXPECT_EQ(got.motor_cmd[j].kp, 60.0f);
    EXPECT_EQ(got.motor_cmd[j].kd, 1.5f);
    EXPECT_FLOAT_EQ(got.motor_cmd[j].q, 0.01f * j);  // FakeRobot's measured q
  }
  EXPECT_FLOAT_EQ(got.motor_cmd[kArmSdkWeightSlot].q, 0.5f);
  ASSERT_EQ(left.back().motor_cmd.size(), 7u);
  EXPECT_FLOAT_EQ(left.back().motor_cmd[0].q, 0.14f);
  EXPECT_EQ(left.back().motor_cmd[6].mode, 0x16);  // motor id 6, status enabled
}

TEST(RobotLink, NeverSendsNonFiniteTargetsOrBadGains) {
  const int domain = dds_domain();
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  RobotLink link(o);
  UpperBodyCommand c;
  c.q[3] = NAN;
  EXPECT_FALSE(link.send(c));
  c.q[3] = 0;
  c.kd[20] = -1;
  EXPECT_FALSE(link.send(c));
  c.kd[20] = 0;
  c.arm_sdk_weight = 1.5;
  EXPECT_FALSE(link.send(c));
  EXPECT_EQ(link.stats(topic::kArmSdk).published, 0u);
  EXPECT_FALSE(link.send(LocoCommand{NAN, 0, 0, 0.7}));
  EXPECT_EQ(link.stats(topic::kSportRequest).published, 0u);
  // The topic output: a non-finite height too is never sent.
  o.loco_output = LocoOutput::kTopic;
  RobotLink topic_link(o);
  EXPECT_FALSE(topic_link.send(LocoCommand{0, 0, 0, NAN}));
  EXPECT_EQ(topic_link.stats(topic::kLocoCmd).published, 0u);
  EXPECT_EQ(topic_link.stats(topic::kLocoCmd).rejected, 1u);
}

TEST(RobotLink, ObservesCommandsOfAnySender) {
  const int domain = dds_domain();
  FakeRobot robot(domain);
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  o.observe_commands = true;
  RobotLink link(o);
  std::mutex mu;
  std::vector<ObservedCommand> seen;
  link.on_command([&](const ObservedCommand& c) {
    std::lock_guard lock(mu);
    seen.push_back(c);
  });
  // Another program (here: a second participant) drives the arms and the legs.
  DdsWire other(loopback_options(domain));
  LowCommand arm;
  arm.motor_cmd[15].q = 0.25f;
  arm.motor_cmd[28].q = -0.5f;
  LocoCommandMessage loco{omnidp::host_time_ns(), 0.3, 0.0, 0.1, 0.7};
  ASSERT_TRUE(wait_for([&] {
    other.publish(topic::kArmSdk, arm);
    other.publish(topic::kLocoCmd, loco);
    std::lock_guard lock(mu);
    return !seen.empty() && seen.back().q_target[0] == 0.25 && seen.back().loco.vx == 0.3;
  }));
  std::lock_guard lock(mu);
  EXPECT_EQ(seen.back().q_target[13], -0.5);
  EXPECT_GE(link.stats(topic::kArmSdk).matched_writers, 1);
}

TEST(DdsWire, DropsAndCountsStatesWithAWrongCrc) {
  const int domain = dds_domain();
  DdsWire a(loopback_options(domain)), b(loopback_options(domain));
  std::atomic<int> delivered{0};
  b.on_low_state(topic::kLowState, [&](const LowState&, int64_t) { ++delivered; });
  LowState bad;
  bad.crc = 12345;
  ASSERT_TRUE(wait_for([&] {
    a.publish_unchecked(topic::kLowState, bad);
    return b.stats(topic::kLowState).dropped_crc >= 3;
  }));
  EXPECT_EQ(delivered.load(), 0);
  EXPECT_EQ(b.stats(topic::kLowState).last_problem, "CRC mismatch");
  ASSERT_TRUE(wait_for([&] {
    a.publish(topic::kLowState, LowState{});  // CRC computed by publish
    return delivered.load() > 0;
  }));
}

// Shared memory (Fast DDS's SHM transport and data sharing) keeps locks in /dev/shm that a
// process killed with SIGKILL can leave held, after which its peers' writes block for good; a
// recorder killed mid-episode froze the simulator that way. Our participants must not use it.
TEST(DdsWire, TalksOverUdpOnlyAndLeavesNothingInDevShm) {
  namespace fs = std::filesystem;
  if (!fs::is_directory("/dev/shm")) GTEST_SKIP() << "no /dev/shm here";
  // Fast DDS's names only: other programs (and other tests running beside this one) use it too.
  const auto shm_entries = [] {
    std::set<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/dev/shm", ec)) {
      const std::string n = e.path().filename();
      if (n.starts_with("fastrtps_") || n.starts_with("sem.fastrtps_") ||
          n.starts_with("fast_datasharing"))
        names.insert(n);
    }
    return names;
  };
  const auto before = shm_entries();
  const int domain = dds_domain();
  std::vector<std::string> created;
  {
    DdsWire a(loopback_options(domain)), b(loopback_options(domain));
    std::atomic<int> states{0}, hands{0};
    b.on_low_state(topic::kLowState, [&](const LowState&, int64_t) { ++states; });
    b.on_hand_state(topic::kLeftHandState, [&](const HandState&, int64_t) { ++hands; });
    ASSERT_TRUE(wait_for([&] {
      a.publish(topic::kLowState, LowState{});
      HandState h;
      h.motor_state.resize(kHandJoints);
      a.publish(topic::kLeftHandState, h);
      return states.load() > 3 && hands.load() > 3;
    }));
    for (const auto& n : shm_entries())
      if (!before.count(n)) created.push_back(n);
  }
  EXPECT_TRUE(created.empty()) << created.size() << " new entries in /dev/shm, e.g. "
                               << created.front();
}

TEST(DdsWire, UnknownInterfaceIsAClearError) {
  DdsOptions o = loopback_options(dds_domain());
  o.iface = "nosuchif0";
  try {
    DdsWire w(o);
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("network interface 'nosuchif0' not found"),
              std::string::npos)
        << e.what();
  }
}

TEST(LinkCheck, ReportsRatesModeMachineAndCompetingWriters) {
  const int domain = dds_domain();
  FakeRobot robot(domain);
  DdsWire other_teleop(loopback_options(domain));
  other_teleop.publish(topic::kArmSdk, LowCommand{});  // creates a writer on rt/arm_sdk
  // Compare with what the fake robot really sent: on a loaded CI machine it may fall short of 500
  // Hz.
  const uint32_t sent_before = robot.published();
  const auto t_before = std::chrono::steady_clock::now();
  const LinkReport r = check_link(loopback_options(domain), 1.5);
  const double sent_hz =
      (robot.published() - sent_before) /
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_before).count();
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems[0]);
  ASSERT_EQ(r.states.size(), 3u);
  EXPECT_GT(r.states[0].samples, 300u);
  EXPECT_GT(sent_hz, 250) << "the fake robot could not keep its rate";
  EXPECT_NEAR(r.states[0].rate_hz, sent_hz, 0.15 * sent_hz);
  EXPECT_NEAR(r.states[1].rate_hz, sent_hz / 5, 0.25 * sent_hz / 5);
  EXPECT_EQ(r.mode_machine, 5);
  EXPECT_EQ(r.arm_sdk_writers, 1);
  EXPECT_EQ(r.lowcmd_writers, 0);
  bool warned = false;
  for (const auto& w : r.warnings)
    warned |= w.find("rt/arm_sdk: two writers fight") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(LinkCheck, SaysWhatToCheckWhenNothingArrives) {
  const int domain = dds_domain();
  const LinkReport r = check_link(loopback_options(domain), 0.3);
  EXPECT_FALSE(r.ok());
  ASSERT_FALSE(r.problems.empty());
  EXPECT_NE(r.problems[0].find("no rt/lowstate on domain " + std::to_string(domain) + " on lo"),
            std::string::npos)
      << r.problems[0];
}

TEST(NetInterfaces, TheRobotNetworkIsTheFirstUpInterfaceOn192_168_123) {
  const std::vector<NetInterface> nics = {
      {"lo", "127.0.0.1", true, true, false},
      {"wlan0", "192.168.123.50", false, false, true},  // down
      {"eth0", "10.0.0.5", true, false, true},
      {"eth1", "192.168.123.222", true, false, true},
      {"eth2", "192.168.123.223", true, false, true},
  };
  const auto nic = robot_network_interface(nics);
  ASSERT_TRUE(nic.has_value());
  EXPECT_EQ(nic->name, "eth1");
  EXPECT_FALSE(robot_network_interface({nics[0], nics[1], nics[2]}).has_value());
  EXPECT_FALSE(robot_network_interface({{"eth9", "192.168.1.23", true, false, true}}).has_value());
}

// Hand states may arrive before the first rt/lowstate: the link must not report a state (whose
// body would be all zeros, mode_machine 0) until the body is heard. Seen as a command sent with
// mode_machine 0 when the hands won the race.
TEST(RobotLink, HandStatesAloneAreNoRobotState) {
  const int domain = dds_domain();
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  RobotLink link(o);
  DdsWire robot(loopback_options(domain));
  HandState h;
  h.motor_state.resize(kHandJoints);
  h.motor_state[2].q = 0.4f;
  ASSERT_TRUE(wait_for([&] {
    robot.publish(topic::kLeftHandState, h);
    return link.stats(topic::kLeftHandState).received > 0;
  }));
  EXPECT_FALSE(link.state().has_value());
  EXPECT_TRUE(link.staleness(omnidp::host_time_ns()).body);
  LowState s;
  s.mode_machine = 5;
  s.motor_state[3].q = 0.2f;
  ASSERT_TRUE(wait_for([&] {
    robot.publish(topic::kLowState, s);
    return link.state().has_value();
  }));
  const RobotState st = *link.state();
  EXPECT_EQ(st.mode_machine, 5);
  EXPECT_FLOAT_EQ(static_cast<float>(st.q[3]), 0.2f);
  EXPECT_FLOAT_EQ(static_cast<float>(st.q[kFirstLeftHand + 2]),
                  0.4f);  // the hand heard before is kept
}
