// The operator's view fed by a real session on the simulator (DDS on loopback) and the
// simulator's LiDAR through the Livox UDP input, published to a sink that keeps what it got.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include "omnidp/lidar/livox_udp_source.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/view/operator_view.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace std::chrono_literals;
using json = nlohmann::json;

namespace {
class NoXr final : public xr::XrSource {
 public:
  std::optional<xr::XrFrame> latest(int64_t) override { return std::nullopt; }
  bool finished(int64_t) const override { return false; }
};

// Keeps the last message and a count per channel; wants what it is told.
class KeepingSink final : public xr::ViewSink {
 public:
  void publish_view(xr::ViewChannel c, std::string_view payload) override {
    std::lock_guard lock(mutex_);
    last_[c] = std::string(payload);
    ++count_[c];
  }
  bool view_wanted(xr::ViewChannel c) const override {
    std::lock_guard lock(mutex_);
    return wanted_.count(c) > 0;
  }
  void want(std::set<xr::ViewChannel> w) {
    std::lock_guard lock(mutex_);
    wanted_ = std::move(w);
  }
  int count(xr::ViewChannel c) const {
    std::lock_guard lock(mutex_);
    const auto it = count_.find(c);
    return it == count_.end() ? 0 : it->second;
  }
  std::string last(xr::ViewChannel c) const {
    std::lock_guard lock(mutex_);
    const auto it = last_.find(c);
    return it == last_.end() ? "" : it->second;
  }

 private:
  mutable std::mutex mutex_;
  std::set<xr::ViewChannel> wanted_;
  std::map<xr::ViewChannel, std::string> last_;
  std::map<xr::ViewChannel, int> count_;
};

std::span<const uint8_t> message_bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}
}  // namespace

TEST(OperatorView, StreamsTheSimulatorsCloudRobotAndHud) {
  const int domain = test::dds_domain();
  KeepingSink sink;
  sink.want({xr::ViewChannel::kCloudFull});
  view::CloudRelay relay;  // the LiDAR input comes first, the view once the session exists
  lidar::LivoxUdpOptions udp;
  udp.bind_address = "127.0.0.1";
  udp.point_port = udp.imu_port = 0;
  lidar::LivoxUdpSource lidar_in(
      udp, [&relay](lidar::HostFrame&& f) { relay.push(f.t_ns, f.frame.points.xyz); });
  sim::SimOptions so;
  so.dds.domain_id = domain;
  so.duration_s = 60;
  so.lidar_port = lidar_in.point_port();
  so.imu_port = lidar_in.imu_port();
  sim::SimRunner runner(so);
  test::Background sim_thread([&](const std::atomic<bool>& stop) { runner.run(stop); });

  NoXr xr;
  session::SessionOptions s;
  s.link.dds.domain_id = domain;
  s.quit_when_source_ends = false;
  session::TeleopSession session(s, xr, nullptr);
  auto view = std::make_unique<view::OperatorView>(session, sink);
  auto attached = relay.attach(*view);
  // Before the session runs: a HUD saying the robot is not heard, and no LiDAR rate made up.
  ASSERT_TRUE(test::wait_for([&] { return sink.count(xr::ViewChannel::kHud) > 0; }));
  test::Background loop([&](const std::atomic<bool>& stop) { session.run(stop); });

  ASSERT_TRUE(test::wait_for([&] { return sink.count(xr::ViewChannel::kCloudFull) >= 3; }, 15s));
  const auto cloud = view::decode_cloud(message_bytes(sink.last(xr::ViewChannel::kCloudFull)));
  EXPECT_EQ(cloud.kind, view::CloudKind::kFull);
  EXPECT_GT(cloud.xyz.size() / 3, 5000u);
  EXPECT_LE(cloud.xyz.size() / 3, 30000u);
  EXPECT_EQ(sink.count(xr::ViewChannel::kCloudCropped), 0);  // nobody wanted it

  ASSERT_TRUE(test::wait_for([&] { return !sink.last(xr::ViewChannel::kRobot).empty(); }));
  const auto robot = json::parse(sink.last(xr::ViewChannel::kRobot));
  EXPECT_NEAR(robot["pelvis_height_m"].get<double>(), 0.793, 0.02);  // the simulator's stance
  ASSERT_TRUE(test::wait_for([&] {
    const auto h = json::parse(sink.last(xr::ViewChannel::kHud));
    return h["robot_ok"] == true && h["lidar_hz"].is_number() && h["lidar_hz"].get<double>() >= 5;
  }));
  const auto hud = json::parse(sink.last(xr::ViewChannel::kHud));
  EXPECT_EQ(hud["recording"], false);
  EXPECT_TRUE(hud["ik_ok_share"].is_null());        // no arm engaged: not measured
  EXPECT_TRUE(hud["xr_to_wire_p50_ms"].is_null());  // no XR frame steered a step

  // The cropped cloud, as the recorder prepares it.
  sink.want({xr::ViewChannel::kCloudCropped});
  const int before = sink.count(xr::ViewChannel::kCloudCropped);
  ASSERT_TRUE(test::wait_for(
      [&] { return sink.count(xr::ViewChannel::kCloudCropped) >= before + 2; }, 10s));
  const auto cropped = view::decode_cloud(message_bytes(sink.last(xr::ViewChannel::kCloudCropped)));
  EXPECT_EQ(cropped.kind, view::CloudKind::kCropped);
  EXPECT_FLOAT_EQ(cropped.crop_radius_m, 1.3f);
  EXPECT_LE(cropped.xyz.size() / 3, 4096u);
  for (size_t i = 0; i < cropped.xyz.size(); i += 3)
    ASSERT_LE(std::hypot(cropped.xyz[i], cropped.xyz[i + 1], cropped.xyz[i + 2]), 1.3 + 0.001);
  const auto st = view->stats();
  // A cloud gives at most one message per wanted channel: two while full and cropped are wanted.
  EXPECT_LE(st.clouds_out, 2 * st.clouds_in);
  EXPECT_GT(st.hud_out, 0u);
  EXPECT_GT(st.robot_out, 0u);

  loop.join();
  attached.reset();  // no cloud reaches the view after this
  view.reset();      // unregisters from the session before it goes
}

TEST(OperatorView, OnlyTheNewestCloudWaitsForTheThread) {
  const int domain = test::dds_domain();
  NoXr xr;
  session::SessionOptions s;
  s.link.dds.domain_id = domain;
  session::TeleopSession session(s, xr, nullptr);
  KeepingSink sink;
  sink.want({xr::ViewChannel::kCloudFull});
  view::OperatorView view(session, sink);
  const std::vector<float> a{1, 0, 0}, b{2, 0, 0};
  for (int i = 0; i < 200; ++i) view.push_cloud(i, i % 2 ? b : a);
  ASSERT_TRUE(test::wait_for([&] { return view.stats().clouds_out > 0; }));
  ASSERT_TRUE(test::wait_for([&] {
    return !sink.last(xr::ViewChannel::kCloudFull).empty() &&
           view::decode_cloud(message_bytes(sink.last(xr::ViewChannel::kCloudFull))).t_ns == 199;
  }));
  const auto st = view.stats();
  EXPECT_EQ(st.clouds_in, 200u);
  EXPECT_EQ(st.clouds_in, st.clouds_out + st.clouds_skipped);  // each one published or replaced
  EXPECT_LT(st.clouds_out, 200u);
}

TEST(Hud, WarningsFromTheSessionsStatus) {
  session::SessionStatus s;
  s.robot_ok = true;
  s.other_command_writers = 1;
  s.recorder.recording = true;
  s.recorder.episode_s = 4.5;
  s.recorder.error = "disk full";
  s.recorder.disk_free_bytes = 500'000'000;
  s.episodes_saved = 2;
  s.last_save = "episode_000001.h5 success";
  robot::Staleness st;
  st.body = false;
  st.left_hand = true;
  st.right_hand = false;
  const auto h = view::make_hud(s, st, 10.0, false, 0.75);
  EXPECT_EQ(h.episode, 3);
  EXPECT_DOUBLE_EQ(h.episode_s, 4.5);
  ASSERT_EQ(h.stale.size(), 1u);
  EXPECT_EQ(h.stale[0], "rt/dex3/left/state");
  auto has = [&](const std::string& w) {
    for (const auto& x : h.warnings)
      if (x.find(w) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has("OTHER WRITER"));
  EXPECT_TRUE(has("left hand not heard"));
  EXPECT_TRUE(has("RECORDING STOPPED: disk full"));
  EXPECT_TRUE(has("disk nearly full"));
  EXPECT_FALSE(has("right hand"));
  EXPECT_EQ(h.last_save, "episode_000001.h5 success");
  EXPECT_FALSE(h.xr_to_wire_p50_ms);  // never measured
  const auto quiet = view::make_hud({}, st, std::nullopt, true, std::nullopt);
  EXPECT_FALSE(quiet.lidar_hz);
  EXPECT_EQ(quiet.stale.back(), "LiDAR");
}
