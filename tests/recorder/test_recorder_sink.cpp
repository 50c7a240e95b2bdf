// The recorder as a sink: samples pushed straight in, no DDS, no sockets, no sleeps.
#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/recorder/recorder.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "test_support.hpp"

using namespace omnidp;

namespace {

recorder::RecorderOptions sink_options(const std::filesystem::path& dir) {
  recorder::RecorderOptions o;
  o.out_dir = dir;
  o.writer.sync_to_disk = false;
  o.prepare.points_per_frame = 256;
  o.min_cropped_points = 1;  // the clouds below are small: no sparse-frame warnings
  return o;
}

dataset::ProprioSample state_at(int64_t t_ns, double q) {
  dataset::ProprioSample p;
  p.t_ns = p.receive_t_ns = t_ns;
  p.q.fill(q);
  return p;
}

// `n` points, half within the 1.3 m crop and half beyond it [m, LiDAR frame].
std::vector<float> cloud(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> near(-0.7f, 0.7f), far(2.f, 5.f);
  std::vector<float> xyz;
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) xyz.push_back(i % 2 ? far(rng) : near(rng));
  return xyz;
}

// A recorder input reporting counters the test sets.
class CountingInput : public recorder::RecorderInput {
 public:
  recorder::InputCounters counters() const override {
    std::lock_guard lock(mutex_);
    return counters_;
  }
  void set(const recorder::InputCounters& c) {
    std::lock_guard lock(mutex_);
    counters_ = c;
  }

 private:
  mutable std::mutex mutex_;
  recorder::InputCounters counters_;
};

}  // namespace

TEST(RecorderSink, WritesWhatIsPushedWithTheFramesPrepared) {
  test::TempDir dir;
  recorder::Recorder rec(sink_options(dir.path()), robot::RobotModel::g1().joint_names());
  EXPECT_FALSE(rec.wait_for_robot(0.0));
  const int64_t before = host_time_ns();
  rec.push(state_at(before, 0.0));  // outside an episode: heard, not recorded
  EXPECT_TRUE(rec.wait_for_robot(0.0));
  rec.push_cloud(before, cloud(1000, 1));  // before the episode: left out
  rec.start_episode();
  const int64_t t0 = host_time_ns();
  // Ended before the start although pushed after it (the assembler's reorder window).
  rec.push_cloud(before, cloud(1000, 2));
  for (int k = 0; k < 200; ++k) {
    const int64_t t = t0 + k * 2'000'000;  // 500 Hz for 0.4 s
    rec.push(state_at(t, 0.001 * k));
    if (k % 10 == 0) {
      dataset::CommandSample c;
      c.t_ns = t;
      c.q_target.fill(0.1);
      rec.push(c);
      dataset::TeleopSample s;
      s.t_ns = t;
      rec.push(s);
    }
    if (k % 50 == 25) rec.push_cloud(t, cloud(1000 + k, k));
  }
  const auto path = rec.stop_episode(1);
  ASSERT_TRUE(path);
  const recorder::RecorderStats stats = rec.stats();
  EXPECT_EQ(stats.dropped, 0u);
  dataset::EpisodeReader r(*path);
  EXPECT_EQ(r.num_rows(dataset::Stream::kProprio), 200);
  EXPECT_EQ(r.num_rows(dataset::Stream::kCommand), 20);
  EXPECT_EQ(r.num_rows(dataset::Stream::kTeleop), 20);
  ASSERT_EQ(r.num_frames(), 4);
  EXPECT_EQ(r.frame_times().front(), t0 + 25 * 2'000'000);
  std::vector<float> xyz(256 * 3);
  r.read_points(3, xyz);
  for (size_t i = 0; i < xyz.size(); i += 3)
    EXPECT_LE(std::sqrt(xyz[i] * xyz[i] + xyz[i + 1] * xyz[i + 1] + xyz[i + 2] * xyz[i + 2]),
              1.3f + 1e-6f);
  EXPECT_EQ(r.attributes().success, 1);
  EXPECT_TRUE(r.attributes().lidar_input.empty()) << "no input: nothing measured";
  const auto rows = r.read_proprio(199, 1);
  EXPECT_DOUBLE_EQ(rows[0].q[20], 0.199);
}

// Every sample pushed is written or counted as dropped: none lost without a count.
TEST(RecorderSink, ASampleNotWrittenIsCountedAsDropped) {
  test::TempDir dir;
  recorder::RecorderOptions o = sink_options(dir.path());
  o.queue_capacity = 16;
  recorder::Recorder rec(o, robot::RobotModel::g1().joint_names());
  rec.start_episode();
  const int64_t t0 = host_time_ns();
  constexpr int kPushed = 5000;
  for (int k = 0; k < kPushed; ++k) rec.push(state_at(t0 + k * 1000, 0.0));
  const auto path = rec.stop_episode(-1);
  ASSERT_TRUE(path);
  const recorder::RecorderStats stats = rec.stats();
  dataset::EpisodeReader r(*path);
  EXPECT_EQ(static_cast<uint64_t>(r.num_rows(dataset::Stream::kProprio)) + stats.dropped,
            static_cast<uint64_t>(kPushed));
  EXPECT_GT(stats.dropped, 0u) << "5000 samples at once through a queue of 16";
}

// The input's counters: absolute in stats(), over the episode in its lidar_input attribute.
TEST(RecorderSink, ReportsItsInputsCountersOverTheEpisode) {
  test::TempDir dir;
  recorder::Recorder rec(sink_options(dir.path()), robot::RobotModel::g1().joint_names());
  CountingInput input;
  recorder::InputCounters c;
  c.livox.emplace();
  c.livox->decode.packets = 100;
  c.livox->decode.skipped[1] = 2;
  c.livox->assembly.lost_packets = 3;
  c.arm_sdk.emplace();
  c.arm_sdk->crc_absent = 7;
  input.set(c);
  rec.set_input(&input);
  rec.start_episode();
  rec.push(state_at(host_time_ns(), 0.0));
  c.livox->decode.packets = 160;
  c.livox->decode.skipped[1] = 5;
  c.livox->assembly.lost_packets = 4;
  input.set(c);
  const recorder::RecorderStats stats = rec.stats();
  EXPECT_EQ(stats.lidar_lost_packets, 4u);
  EXPECT_EQ(stats.lidar_invalid, 5u);
  EXPECT_EQ(stats.arm_sdk_crc_absent, 7u);
  const auto path = rec.stop_episode(-1);
  rec.set_input(nullptr);
  ASSERT_TRUE(path);
  const auto j = nlohmann::json::parse(dataset::EpisodeReader(*path).attributes().lidar_input);
  EXPECT_EQ(j["packets"], 60);
  EXPECT_EQ(j["packets_rejected"]["too_short"], 3);
  EXPECT_EQ(j["lost_packets"], 1);
  EXPECT_EQ(j["crc_checked"], 0);
}
