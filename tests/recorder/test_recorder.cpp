// Recording from the simulator over the real wire (DDS on loopback, Livox UDP), with commands
// from a second program, into a real episode file that the reader accepts.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/lidar/livox_packet.hpp"
#include "omnidp/recorder/wire_input.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "recorder_loopback.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace std::chrono_literals;

namespace {
using test::loopback_recorder_options;

// Livox point packets to a recorder's LiDAR port: 96 points each, 0.48 ms of sensor time apart.
class LivoxSender {
 public:
  explicit LivoxSender(uint16_t port) : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~LivoxSender() { ::close(fd_); }
  bool ok() const { return fd_ >= 0; }
  // Packet k (sensor time 7 s + k · 0.48 ms).
  void send(int k) {
    lidar::LivoxHeader h;
    h.data_type = 1;
    h.udp_cnt = static_cast<uint16_t>(k);
    h.time_interval = 4800;
    h.timestamp_ns = 7'000'000'000ULL + static_cast<uint64_t>(k) * 480'000;
    const auto b = lidar::encode_livox_points(h, xyz_, {});
    ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }

 private:
  int fd_;
  sockaddr_in to_{};
  std::vector<float> xyz_ = std::vector<float>(96 * 3, 0.5f);
};

// The embedded simulator on `domain`, its LiDAR and IMU sent to `rec`'s ports, stepping for
// `duration_s` of simulated time or until the test ends (stopped and joined, also after a failed
// ASSERT).
struct SimFeed {
  SimFeed(int domain, const recorder::WireRecorder& rec, double duration_s)
      : runner(options(domain, rec, duration_s)) {}
  static sim::SimOptions options(int domain, const recorder::WireRecorder& rec, double duration_s) {
    sim::SimOptions so;
    so.dds.domain_id = domain;
    so.duration_s = duration_s;
    so.lidar_port = rec.lidar_port();
    so.imu_port = rec.imu_port();
    return so;
  }
  sim::SimRunner runner;
  test::Background thread{[this](const std::atomic<bool>& stop) { runner.run(stop); }};
};

// Options under which every simulated frame is "sparse" and every joint-state sample a "gap"
// (500 Hz samples are 2 ms apart): each warning comes at once.
recorder::WireRecorderOptions warn_of_everything(const std::filesystem::path& dir, int domain) {
  recorder::WireRecorderOptions ro = loopback_recorder_options(dir, domain);
  ro.writer.sync_to_disk = false;
  ro.min_cropped_points = 1'000'000;
  ro.proprio_gap_ns = 1'000'000;
  return ro;
}
}  // namespace

TEST(Recorder, RecordsTheSimulatorAndAnotherProgramsCommands) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = loopback_recorder_options(dir.path(), domain);
  ro.writer.sim = true;
  ro.writer.task = "pick the red box";
  ro.writer.sync_to_disk = false;
  recorder::WireRecorder rec(ro);
  SimFeed sim_feed(domain, rec, 4.5);

  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  lo.loco_output = robot::LocoOutput::kTopic;  // its loco on rt/omnidp/loco_cmd, height included
  robot::RobotLink teleop(lo);                 // "another program" driving the arm
  ASSERT_TRUE(test::wait_for([&] { return teleop.state().has_value(); }));
  ASSERT_TRUE(rec.wait_for_robot(10));
  rec.start_episode();
  for (int k = 0; k < 150; ++k) {  // 3 s at 50 Hz
    if (auto s = teleop.state()) {
      robot::UpperBodyCommand c;
      for (int i = 0; i < robot::kNumUpperBody; ++i) {
        c.q[i] = s->q[15 + i];
        c.kp[i] = 80;
        c.kd[i] = 3;
      }
      c.q[3] = -0.4;  // left elbow (joint 18), forearm up, clear of the table
      teleop.send(c);
      teleop.send(robot::LocoCommand{-0.1, 0.0, 0.0, 0.74});  // away from the table
    }
    std::this_thread::sleep_for(20ms);
  }
  const recorder::RecorderStats st = rec.stats();
  const auto path = rec.stop_episode(1);
  ASSERT_TRUE(path);
  EXPECT_EQ(st.dropped, 0u);

  dataset::EpisodeReader r(*path);
  EXPECT_EQ(r.attributes().status, "complete");
  EXPECT_EQ(r.attributes().success, 1);
  EXPECT_TRUE(r.attributes().sim);
  EXPECT_EQ(r.attributes().task, "pick the red box");
  // 10 Hz and 500 Hz for about 3 s (a loaded machine may stretch or shorten it a little).
  EXPECT_NEAR(static_cast<double>(r.num_frames()), 30, 6);
  EXPECT_NEAR(static_cast<double>(r.num_rows(dataset::Stream::kProprio)), 1500, 300);
  EXPECT_GT(r.num_rows(dataset::Stream::kCommand), 100);
  // No frame that ended before the episode began (it would have no joint state before it).
  const auto first_state = r.read_proprio(0, 1);
  ASSERT_EQ(first_state.size(), 1u);
  EXPECT_GE(r.frame(0).t_ns, r.attributes().start_time_ns);
  EXPECT_LT(first_state[0].t_ns - r.frame(0).t_ns, 5'000'000)
      << "frame 0 predates the joint states";
  // The last frames carry the command in force and the arm that followed it.
  const dataset::Frame last = r.frame(r.num_frames() - 1);
  EXPECT_NEAR(last.action[3], -0.4, 1e-6);
  EXPECT_NEAR(last.qpos[18], -0.4, 0.07);
  EXPECT_NEAR(last.loco.vx, -0.1, 1e-9);
  EXPECT_NEAR(last.loco.height, 0.74, 1e-9);
  double max_r = 0;
  for (size_t i = 0; i < last.xyz.size() / 3; ++i)
    max_r = std::max(max_r, std::sqrt(double(last.xyz[3 * i]) * last.xyz[3 * i] +
                                      double(last.xyz[3 * i + 1]) * last.xyz[3 * i + 1] +
                                      double(last.xyz[3 * i + 2]) * last.xyz[3 * i + 2]));
  EXPECT_LE(max_r, 1.3);
  EXPECT_GT(max_r, 0.5);  // real scene points, not zeros
}

// Its link is a participant of its own: until it has discovered the simulator's writers and a
// sender's, an episode would record those joints as NaN. unheard() says which, until it hears.
TEST(Recorder, SaysWhatItDoesNotHearYetUntilTheSimulatorAndAnAdvertisedSenderAreHeard) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorder rec(loopback_recorder_options(dir.path(), domain));
  const std::vector<std::string> topics{robot::topic::kArmSdk, robot::topic::kLeftHandCmd,
                                        robot::topic::kRightHandCmd, robot::topic::kLocoCmd};
  const auto before = rec.unheard(topics, true);
  ASSERT_EQ(before.size(), 7u);
  EXPECT_EQ(before[0], "the joint state (rt/lowstate)");
  EXPECT_EQ(before[1], "the left hand's state (rt/dex3/left/state)");
  EXPECT_EQ(before[3], "the commands on rt/arm_sdk");
  EXPECT_EQ(rec.unheard(topics, false).size(), 5u);  // the hands left out

  SimFeed sim_feed(domain, rec, 0);
  robot::RobotLinkOptions lo;
  lo.dds.domain_id = domain;
  lo.loco_output = robot::LocoOutput::kTopic;
  robot::RobotLink sender(lo);  // sends nothing: no writer exists yet
  EXPECT_EQ(sender.command_topics(), topics);
  ASSERT_TRUE(test::wait_for([&] { return rec.unheard({}, true).empty(); }, 20s));
  EXPECT_EQ(rec.unheard(topics, true).size(), 4u);  // the states heard, no command writer

  sender.advertise_commands();  // the writers, still without a message
  const std::atomic<bool> stop{false};
  const auto left = rec.wait_until_heard(topics, true, 20.0, stop);
  EXPECT_TRUE(left.empty()) << left.front();
  EXPECT_EQ(sender.stats(robot::topic::kArmSdk).published, 0u);
}

TEST(Recorder, DiscardRemovesTheEpisode) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorder rec(loopback_recorder_options(dir.path(), domain));
  rec.start_episode();
  EXPECT_THROW(rec.start_episode(), std::logic_error);
  rec.discard_episode();
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  EXPECT_FALSE(rec.stop_episode());
}

TEST(Recorder, WarnsAtOnceAboutSparseFramesAndJointGapsAndStoresTeleopRows) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorder rec(warn_of_everything(dir.path(), domain));
  const test::RecorderWarnings warnings(rec);
  SimFeed sim_feed(domain, rec, 3.0);
  ASSERT_TRUE(rec.wait_for_robot(3.0));
  rec.start_episode();
  for (int k = 0; k < 20; ++k) {
    dataset::TeleopSample t;
    t.t_ns = omnidp::host_time_ns();
    t.ik_ok = k % 2 == 0;
    t.latency_ns = {k, 2 * k, 3 * k};
    rec.push(t);
    std::this_thread::sleep_for(50ms);
  }
  // Saved by the writer thread: the caller gets the result in the callback, with every row.
  std::promise<recorder::Recorder::SaveResult> saved;
  ASSERT_TRUE(rec.save_episode_async(
      1, [&](const recorder::Recorder::SaveResult& r) { saved.set_value(r); }));
  EXPECT_FALSE(rec.recording());
  EXPECT_FALSE(rec.save_episode_async(1, nullptr));  // nothing open any more
  rec.start_episode();                               // waits for the save in progress
  rec.discard_episode();
  const auto result = saved.get_future().get();
  const auto path = result.path;
  const auto& st = result.stats;
  ASSERT_TRUE(path) << result.error;
  EXPECT_GT(st.episode_s, 0.9);
  EXPECT_GT(st.sparse_frames, 5u);
  EXPECT_GT(st.proprio_gaps, 200u);
  EXPECT_EQ(st.teleop, 20u);
  // One of each kind at once, then at most one per second (about 1 s of recording).
  const int sparse = warnings.count("LiDAR frame with only"),
            gaps = warnings.count("joint-state gap");
  EXPECT_GE(sparse, 1);
  EXPECT_LE(sparse, 3);
  EXPECT_GE(gaps, 1);
  EXPECT_LE(gaps, 3);
  dataset::EpisodeReader r(*path);
  const auto rows = r.read_teleop(0, r.num_rows(dataset::Stream::kTeleop));
  ASSERT_EQ(rows.size(), 20u);
  EXPECT_EQ(rows[7].latency_ns[2], 21);
  EXPECT_FALSE(rows[7].ik_ok);
}

TEST(Recorder, CountsSparseFramesWithoutWarningWhenAskedTo) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = warn_of_everything(dir.path(), domain);
  ro.warn_sparse_frames = false;  // every frame is sparse, and only counted
  recorder::WireRecorder rec(ro);
  const test::RecorderWarnings warnings(rec);
  SimFeed sim_feed(domain, rec, 20.0);  // stopped when the test ends
  ASSERT_TRUE(rec.wait_for_robot(3.0));
  rec.start_episode();
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (rec.stats().sparse_frames < 5 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  EXPECT_GE(rec.stats().sparse_frames, 5u);  // counted
  const auto path = rec.stop_episode();
  ASSERT_TRUE(path);
  dataset::EpisodeReader r(*path);
  EXPECT_GE(r.num_frames(), 5);
  EXPECT_EQ(warnings.count("LiDAR frame with only"), 0);
  EXPECT_GE(warnings.count("joint-state gap"), 1);  // the other warnings still come
}

TEST(Recorder, LeavesOutAFrameThatEndedBeforeTheEpisodeStarted) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = loopback_recorder_options(dir.path(), domain);
  ro.writer.sync_to_disk = false;
  recorder::WireRecorder rec(ro);
  LivoxSender lidar(rec.lidar_port());
  ASSERT_TRUE(lidar.ok());
  int k = 0;
  // Sensor time [first, last) in 0.48 ms packets, sent at once (the clock mapping takes the
  // least delayed packet, so the frames land at about the moment they are sent).
  auto send_until = [&](uint64_t sensor_end_ns) {
    for (; static_cast<uint64_t>(k) * 480'000 < sensor_end_ns; ++k) lidar.send(k);
  };
  send_until(100'000'000);  // the first frame's points, all before the start
  std::this_thread::sleep_for(50ms);
  rec.start_episode();
  // The next packets close the first frame (delivered now, after the start), then two more.
  std::this_thread::sleep_for(20ms);
  send_until(250'000'000);
  std::this_thread::sleep_for(100ms);
  send_until(400'000'000);
  std::this_thread::sleep_for(200ms);
  const auto path = rec.stop_episode(1);
  ASSERT_TRUE(path);
  dataset::EpisodeReader r(*path);
  ASSERT_GE(r.num_frames(), 1);
  for (int64_t i = 0; i < r.num_frames(); ++i)
    EXPECT_GE(r.frame(i).t_ns, r.attributes().start_time_ns) << "frame " << i;
}

// The status line's question (stats() from other threads, as `omnidp record` and `teleop
// --record` ask on a terminal) while LiDAR frames arrive fast: no lock order inversion between
// the recorder and its LiDAR source. Deadlocked within seconds before the fix.
TEST(Recorder, StatsWhileFramesArriveNeverDeadlocks) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = loopback_recorder_options(dir.path(), domain);
  ro.writer.sync_to_disk = false;
  ro.udp.receive_imu = false;
  ro.udp.assembler.frame_period_ns = 10'000'000;  // 100 frames a second
  ro.udp.assembler.reorder_window_ns = 2'000'000;
  ro.min_cropped_points = 1;  // no sparse-frame warnings for the tiny frames
  recorder::WireRecorder rec(ro);
  LivoxSender lidar(rec.lidar_port());
  ASSERT_TRUE(lidar.ok());
  std::atomic<bool> stop{false}, finished{false};
  std::atomic<uint64_t> stats_calls{0};
  std::thread watchdog([&] {
    const auto end = std::chrono::steady_clock::now() + 40s;
    while (!finished && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
    if (!finished) {
      std::fprintf(stderr, "DEADLOCK: stats() stopped answering after %llu calls\n",
                   static_cast<unsigned long long>(stats_calls.load()));
      std::_Exit(1);
    }
  });
  rec.start_episode();
  std::vector<std::thread> askers;
  for (int i = 0; i < 2; ++i)
    askers.emplace_back([&] {
      while (!stop) {
        rec.stats();
        ++stats_calls;
        std::this_thread::sleep_for(50us);
      }
    });
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; std::chrono::steady_clock::now() - start < 4s; ++k) {
    lidar.send(k);
    if (k % 10 == 9)
      std::this_thread::sleep_until(start + std::chrono::microseconds(480) * (k + 1));  // real time
  }
  stop = true;
  for (auto& t : askers) t.join();
  const auto s = rec.stats();
  const auto path = rec.stop_episode(1);
  finished = true;
  watchdog.join();
  ASSERT_TRUE(path);
  EXPECT_GT(s.frames, 200u);
  EXPECT_GT(stats_calls.load(), 1000u);
  EXPECT_TRUE(s.disk_free_bytes.has_value());
}
