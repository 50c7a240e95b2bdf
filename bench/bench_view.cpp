// The operator view's server-side cost per message: a 20k-point scan encoded (full), cropped and
// encoded as the recorder prepares it, the robot's FK and JSON, the HUD's JSON; and the same scan
// as JSON text (a float array, what a naive stream would send) as the peer to compare against.
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>
#include <random>

#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "omnidp/view/view_messages.hpp"

using namespace omnidp;

namespace {
const std::vector<float>& scan() {
  static const std::vector<float> s = [] {
    sim::SyntheticEpisodeOptions o;  // 20k rays, the table scene
    std::mt19937_64 rng(3);
    return sim::synthetic_scan(0, o, rng);
  }();
  return s;
}

void BM_EncodeFullScan(benchmark::State& state) {
  std::string out;
  for (auto _ : state) {
    view::encode_cloud(view::CloudKind::kFull, 1, scan(), 30000, NAN, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points"] = static_cast<double>(scan().size() / 3);
  state.counters["bytes"] = static_cast<double>(out.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(scan().size() / 3));
}
BENCHMARK(BM_EncodeFullScan);

void BM_FullScanAsJson(benchmark::State& state) {  // the peer: the same points as JSON text
  std::string out;
  for (auto _ : state) {
    nlohmann::json j = scan();
    out = j.dump();
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = static_cast<double>(out.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(scan().size() / 3));
}
BENCHMARK(BM_FullScanAsJson);

void BM_CropAndEncode(benchmark::State& state) {
  lidar::PrepareOptions po;
  std::mt19937_64 rng(1);
  lidar::PreparedFrame prepared;
  std::string out;
  for (auto _ : state) {
    lidar::prepare_frame(scan(), po, rng, prepared);
    view::encode_cloud(view::CloudKind::kCropped, 1, prepared.xyz, 4096, 1.3f, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = static_cast<double>(out.size());
}
BENCHMARK(BM_CropAndEncode);

void BM_RobotMessage(benchmark::State& state) {
  const auto m = view::RobotViewModel::make(robot::RobotModel::g1());
  robot::KinematicsData fk;
  robot::RobotState s;
  s.q.fill(0.1);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (auto _ : state) {
    const auto v = view::robot_view(m, fk, s, {t, t}, {true, true}, {true, false});
    auto msg = view::robot_message(v);
    benchmark::DoNotOptimize(msg.data());
  }
}
BENCHMARK(BM_RobotMessage);

void BM_HudMessage(benchmark::State& state) {
  view::HudState h;
  h.recording = true;
  h.lidar_hz = 10;
  h.warnings = {"OTHER WRITER: another program commands the arms"};
  h.last_save = "episode_000003.h5 success: 31.2 s, 312 frames, 0 dropped";
  for (auto _ : state) {
    auto msg = view::hud_message(h);
    benchmark::DoNotOptimize(msg.data());
  }
}
BENCHMARK(BM_HudMessage);
}  // namespace

BENCHMARK_MAIN();
