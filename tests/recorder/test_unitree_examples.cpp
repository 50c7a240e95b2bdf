// Unitree's own SDK programs against our simulator and recorder, played by the CycloneDDS peer
// (tests/robot/cyclone_peer.c) as unitree_sdk2's examples send them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/recorder/wire_input.hpp"
#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/robot/link_check.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/validation/validate.hpp"
#include "recorder_loopback.hpp"
#include "robot_test_util.hpp"

using namespace omnidp;

namespace {
// The simulator on `domain` running on its own thread, feeding a recorder (LiDAR included).
struct RecordedSim {
  test::TempDir dir;
  recorder::WireRecorder rec;
  sim::SimRunner runner;
  std::atomic<bool> stop{false};
  sim::SimStats end_stats;
  std::thread thread;
  static recorder::WireRecorderOptions options(const std::filesystem::path& dir, int domain) {
    recorder::WireRecorderOptions ro = test::loopback_recorder_options(dir, domain);
    ro.writer.sync_to_disk = false;
    return ro;
  }
  static sim::SimOptions sim_options(int domain, const recorder::WireRecorder& rec) {
    sim::SimOptions so;
    so.dds.domain_id = domain;
    so.lidar_port = rec.lidar_port();
    so.imu_port = rec.imu_port();
    return so;
  }
  explicit RecordedSim(int domain)
      : rec(options(dir.path(), domain)),
        runner(sim_options(domain, rec)),
        thread([this] { end_stats = runner.run(stop); }) {}
  void finish() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  ~RecordedSim() { finish(); }
};
}  // namespace

// g1_arm7_sdk_dds_example: rt/arm_sdk with crc 0 and mode 0 on every motor, waist and arms, the
// weight 1 then ramped to 0. The G1 takes these; so must the simulator (it moves, waist
// included), the recorder (it records them) and the counters (crc_absent, nothing dropped).
TEST(UnitreeExamples, ArmSdkExampleMovesTheSimulatorAndIsRecorded) {
  const int domain = test::dds_domain();
  RecordedSim world(domain);
  recorder::Recorder& rec = world.rec;
  robot::DdsWire observer(test::loopback_options(domain));
  std::atomic<uint64_t> seen{0};
  observer.on_low_command(robot::topic::kArmSdk,
                          [&](const robot::LowCommand&, int64_t) { ++seen; });
  ASSERT_TRUE(rec.wait_for_robot(5.0));
  rec.start_episode();

  test::ChildProcess peer({OMNIDP_CYCLONE_PEER, std::to_string(domain), "1.5", "--arm-example"},
                          test::cyclone_environment());
  // omnidp doctor's check, meanwhile.
  auto link = std::async(std::launch::async,
                         [&] { return robot::check_link(test::loopback_options(domain), 3.0); });
  const std::string report = peer.wait_output();
  const robot::LinkReport doctor = link.get();
  const auto st = rec.stats();
  const auto path = rec.stop_episode(-1);
  world.finish();
  SCOPED_TRACE("peer: " + report);
  std::printf("peer: %s", report.c_str());
  ASSERT_FALSE(report.empty());
  const auto j = nlohmann::json::parse(report);
  const auto held = j["held"].get<std::vector<double>>();  // joints 12..28 after the lift
  const auto end = j["end"].get<std::vector<double>>();    // ... after weight 0
  ASSERT_EQ(held.size(), 17u);
  ASSERT_EQ(end.size(), 17u);
  // Lifted: shoulder roll ±π/2, elbows π/2 (kp 60 against gravity: within 0.2 rad), waist yaw 0.3.
  EXPECT_NEAR(held[16 - 12], M_PI / 2, 0.2) << "left shoulder roll";
  EXPECT_NEAR(held[23 - 12], -M_PI / 2, 0.2) << "right shoulder roll";
  EXPECT_NEAR(held[18 - 12], M_PI / 2, 0.2) << "left elbow";
  EXPECT_NEAR(held[12 - 12], 0.3, 0.05) << "waist yaw";
  // Weight 0: the robot's own controller has the arms and waist again (its nominal pose, 0).
  for (int i = 0; i < 17; ++i)
    EXPECT_NEAR(end[i], 0.0, 0.1) << "joint " << 12 + i << " after weight 0";

  // Nothing dropped: every sample delivered, counted as without CRC.
  const auto arm = observer.stats(robot::topic::kArmSdk);
  EXPECT_EQ(arm.dropped_crc, 0u);
  EXPECT_GT(arm.crc_absent, 400u);
  EXPECT_EQ(arm.crc_absent, arm.received);
  EXPECT_GT(seen.load(), 400u);
  // The recorder has them: a command row each, counted as without CRC.
  EXPECT_GT(st.commands, 400u);
  EXPECT_GT(st.arm_sdk_crc_absent, 400u);
  EXPECT_EQ(st.commands_dropped, 0u);
  // And doctor says so.
  ASSERT_EQ(doctor.commands.size(), 2u);
  EXPECT_EQ(doctor.commands[0].topic, "rt/arm_sdk");
  EXPECT_GT(doctor.commands[0].samples, 50u);  // 3 s of listening, discovery included
  EXPECT_NEAR(doctor.commands[0].rate_hz, 50, 10);
  EXPECT_EQ(doctor.commands[0].stats.crc_absent, doctor.commands[0].samples);
  bool told = false;
  for (const auto& w : doctor.warnings)
    told |=
        w.find("rt/arm_sdk:") != std::string::npos && w.find("without a CRC") != std::string::npos;
  EXPECT_TRUE(told) << "doctor does not say the arm commands come without a CRC";
  // The simulator's locomotion service answered doctor's GetFsmId: walking.
  EXPECT_TRUE(doctor.loco_answered);
  EXPECT_EQ(doctor.loco_fsm_id, 500);
  EXPECT_GT(doctor.loco_answer_ms, 0);
  ASSERT_TRUE(path);
  dataset::EpisodeReader r(*path);
  EXPECT_GT(r.num_rows(dataset::Stream::kCommand), 400);
  // Each row keeps the weight it was sent at: 1 while lifting, the ramp, then 0.
  const auto rows = r.read_commands(0, r.num_rows(dataset::Stream::kCommand));
  int full = 0, ramp = 0, zero = 0;
  for (const auto& c : rows) {
    full += c.arm_weight == 1.0;
    ramp += c.arm_weight > 0 && c.arm_weight < 1;
    zero += c.arm_weight == 0.0;
  }
  EXPECT_GT(full, 200);
  EXPECT_GT(ramp, 50);
  EXPECT_GT(zero, 50);
  // Every body slot the example set is kept, the waist included, with the mask of what was set:
  // rt/arm_sdk's 12..28, never the legs (NaN: never commanded) nor the hands (not sent).
  double waist_yaw_max = 0;
  for (const auto& c : rows) {
    for (int k = 0; k < 43; ++k) {
      ASSERT_EQ(c.set_mask[k], k >= 12 && k <= 28 ? 1 : 0) << "joint " << k;
      if (k < 12 || k > 28) {
        ASSERT_TRUE(std::isnan(c.q_target_all[k])) << "joint " << k;
      }
    }
    for (int i = 0; i < 14; ++i) ASSERT_EQ(c.q_target_all[15 + i], c.q_target[i]);
    waist_yaw_max = std::max(waist_yaw_max, c.q_target_all[12]);
  }
  EXPECT_NEAR(waist_yaw_max, 0.3, 1e-6);
  const auto weights = r.read_doubles(dataset::path::kActionWeight, 0, r.num_frames());
  EXPECT_TRUE(std::any_of(weights.begin(), weights.end(), [](double w) { return w < 1; }));
}

// g1_loco_client_example: unitree_api requests on rt/api/sport/request, each answer matched by
// its id. The simulator walks (pelvis moved by the velocity, for its duration), takes the
// stand height, refuses what the robot refuses; the recorder records the loco command.
TEST(UnitreeExamples, LocoClientExampleWalksTheSimulatorAndIsRecorded) {
  const int domain = test::dds_domain();
  RecordedSim world(domain);
  recorder::Recorder& rec = world.rec;
  sim::SimRunner& runner = world.runner;
  ASSERT_TRUE(rec.wait_for_robot(5.0));
  rec.start_episode();
  const double walk_s = 1.5;
  // Two readers of its requests: the simulator's service and the recorder. The recorder, a
  // best-effort reader, drops what a writer sends before it has matched that writer (discovery
  // on its side can lag the writer's, under load): the peer starts its calls once the recorder
  // says it has (a file the peer waits for). Once, in CI, 2 of the 3 rows came without this.
  const auto go_file = world.dir.path() / "go";
  test::ChildProcess peer(
      {OMNIDP_CYCLONE_PEER, std::to_string(domain), "1.5", "--loco-client", "2", go_file.string()},
      test::cyclone_environment());
  const std::atomic<bool> never{false};
  const auto unheard =
      world.rec.wait_until_heard({robot::topic::kSportRequest}, false, 10.0, never);
  ASSERT_TRUE(unheard.empty()) << unheard.front();
  std::ofstream(go_file).put('\n');
  const std::string report = peer.wait_output();
  // The height target is reached at 0.2 m/s: wait for it rather than for a time.
  ASSERT_TRUE(test::wait_for([&] { return std::abs(runner.base_pose()[2] - 0.7) < 1e-6; }));
  // The requests' rows (the velocity, the height, the velocity refused in damp) written: a
  // DDS delivery lags the service's answers on a slow (sanitized) build. The recorder observes
  // rt/api/sport/request best effort (it must match best-effort writers too, docs/dds.md): under
  // TSan (5-15x slower) one of the burst of requests at the end has been lost on the way (2 of 3
  // rows, twice in about ten TSan runs), which no acknowledgement can catch. There one may be
  // missing, and then which one decides what the rows can show.
  const size_t rows_wanted = std::getenv("OMNIDP_SANITIZED") ? 2 : 3;
  EXPECT_TRUE(test::wait_for([&] { return rec.stats().commands >= rows_wanted; }));
  const auto path = rec.stop_episode(-1);
  world.finish();
  SCOPED_TRACE("peer: " + report);
  std::printf("peer: %s", report.c_str());
  ASSERT_FALSE(report.empty());
  const auto j = nlohmann::json::parse(report);
  std::map<std::string, nlohmann::json> calls;
  for (const auto& c : j["calls"]) calls[c["name"].get<std::string>()] = c;
  EXPECT_EQ(calls["get_fsm_id"]["code"], 0);
  EXPECT_EQ(nlohmann::json::parse(calls["get_fsm_id"]["data"].get<std::string>())["data"], 500);
  EXPECT_EQ(calls["set_velocity"]["code"], 0);
  EXPECT_EQ(calls["get_stand_height"]["code"], 0);
  EXPECT_NEAR(nlohmann::json::parse(calls["get_stand_height"]["data"].get<std::string>())["data"]
                  .get<double>(),
              0.793, 1e-9);
  EXPECT_EQ(calls["set_stand_height"]["code"], 0);
  EXPECT_EQ(calls["set_fsm_id_invalid"]["code"], 7302);
  EXPECT_EQ(calls["damp"]["code"], 0);
  EXPECT_EQ(calls["set_velocity_in_damp"]["code"], 7301);
  EXPECT_EQ(calls["start"]["code"], 0);
  // 0.4 m/s turning at 0.2 rad/s for 1.5 s: 0.6 m along an arc, 0.3 rad of yaw.
  const auto pose = world.end_stats.base_pose;
  std::printf(
      "pelvis after the walk: x %.4f m, y %.4f m (%.4f m from the start), z %.4f m, yaw %.4f rad\n",
      pose[0], pose[1], std::hypot(pose[0], pose[1]), pose[2], pose[3]);
  // The duration runs on the host's clock: a simulation that lags steps less simulated time
  // under it. It catches up a lag of up to max_lag_s and gives a longer one up (counted in
  // lag_given_up_s), so over the walk's host-clock duration it stepped the duration, less at most
  // what it gave up in the whole run and the lag it may hold at either end. Under ASan beside
  // other tests the simulator fell behind by a quarter (1.106 s stepped in the 1.5 s, once in
  // CI); that is given up time, and the same bounds hold. The path below is judged against the
  // simulated time the velocity was in force.
  const double walked_s = world.end_stats.loco_velocity_sim_s;
  const double given_up_s = world.end_stats.lag_given_up_s, max_lag_s = sim::SimOptions{}.max_lag_s;
  std::printf(
      "velocity in force for %.3f s of simulated time (requested %.3f s; %.3f s given up in the "
      "run)\n",
      walked_s, walk_s, given_up_s);
  EXPECT_LT(walked_s, walk_s + max_lag_s + 0.02);
  EXPECT_GT(walked_s + given_up_s, walk_s - max_lag_s - 0.02);
  EXPECT_GT(walked_s, 0.3 * walk_s);  // it walked at all: the path below means something
  EXPECT_NEAR(std::hypot(pose[0], pose[1]), 0.4 * walked_s, 0.02) << pose[0] << ", " << pose[1];
  EXPECT_NEAR(pose[3], 0.2 * walked_s, 0.005);
  EXPECT_NEAR(pose[2], 0.7, 1e-6);
  EXPECT_EQ(world.end_stats.loco.velocities, 1u);
  EXPECT_EQ(world.end_stats.loco.refused, 2u);
  // The recorder: the velocity while it was in force, zero after; the height from its request
  // on, NaN (never commanded) before.
  ASSERT_TRUE(path);
  dataset::EpisodeReader r(*path);
  const auto rows = r.read_commands(0, r.num_rows(dataset::Stream::kCommand));
  ASSERT_GE(rows.size(), rows_wanted);
  if (rows.size() < 3) {  // a sanitizer build only: which request was lost decides the rest
    std::cerr << "one of the recorded requests was lost on the best-effort reader under the "
                 "sanitizer's slowness: the rows' content is judged in the normal build\n";
    return;
  }
  EXPECT_EQ(rows[0].loco.vx, 0.4);
  EXPECT_EQ(rows[0].loco.dyaw, 0.2);
  EXPECT_TRUE(std::isnan(rows[0].loco.height));
  bool height = false, stopped = false;
  for (const auto& c : rows) {
    height |= c.loco.height == 0.7;
    stopped |= c.loco.height == 0.7 && c.loco.vx == 0;
  }
  EXPECT_TRUE(height);
#ifdef OMNIDP_SANITIZED
  // Under ASan beside the other tests the row after the velocity's end was once not recorded
  // before the episode stopped (CI, 385d208: the simulator 1.452 s into the 1.5 s): there the
  // rows' timing is reported, their content judged in the normal build, as above.
  if (!stopped) std::cerr << "no row with the velocity ended before the episode stopped\n";
#else
  EXPECT_TRUE(stopped) << "the velocity is still in force after its duration";
#endif
  const auto frame_loco = r.read_doubles(dataset::path::kLocoCommand, 0, r.num_frames());
  bool walking_frame = false;
  for (int64_t k = 0; k < r.num_frames(); ++k) walking_frame |= frame_loco[k * 4] == 0.4;
  EXPECT_TRUE(walking_frame);
}

// A G1 with its Dex3 hands off sends no rt/dex3/*/state: the hand joints are NaN (never 0.0, a
// pose), the recorder says so at once, and the validator reports it without calling it corrupt.
TEST(UnitreeExamples, HandsOffAreRecordedAsNotHeard) {
  const int domain = test::dds_domain();
  test::TempDir dir;
  recorder::WireRecorderOptions ro = test::loopback_recorder_options(dir.path(), domain);
  ro.writer.sync_to_disk = false;
  recorder::WireRecorder rec(ro);
  const test::RecorderWarnings warnings(rec);
  test::ChildProcess robot_peer({OMNIDP_CYCLONE_PEER, std::to_string(domain), "3", "--no-hands"},
                                test::cyclone_environment());
  ASSERT_TRUE(rec.wait_for_robot(5.0));
  rec.start_episode();
  // Within 1 s of the episode: both hands said to be missing.
  ASSERT_TRUE(test::wait_for([&] { return warnings.count("Dex3 hand not heard") == 2; },
                             std::chrono::milliseconds(1000)));
  ASSERT_TRUE(test::wait_for([&] { return rec.stats().proprio > 200; }));
  const auto st = rec.stats();
  const auto path = rec.stop_episode(-1);
  robot_peer.wait_output();
  ASSERT_TRUE(path);
  EXPECT_GT(st.hand_unheard_rows[0], 0u);
  EXPECT_EQ(st.hand_unheard_rows[0], st.hand_unheard_rows[1]);
  dataset::EpisodeReader r(*path);
  const auto rows = r.read_proprio(0, r.num_rows(dataset::Stream::kProprio));
  ASSERT_FALSE(rows.empty());
  for (const auto& p : rows) {
    for (int j = 29; j < 43; ++j) ASSERT_TRUE(std::isnan(p.q[j])) << "joint " << j;
    ASSERT_TRUE(std::isfinite(p.q[0]));
  }
  const auto report = validation::validate_episode(*path);
  bool unheard = false, corrupt = false;
  for (const auto& f : report.findings) {
    unheard |= f.rule == "hands.unheard";
    corrupt |= f.rule == "values.finite";
  }
  EXPECT_TRUE(unheard);
  EXPECT_FALSE(corrupt);
}
