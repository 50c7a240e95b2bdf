// LiDAR pipeline speed: Livox packet decoding (points/s) and prepare_frame on a 20k-point scan.
//   bench_lidar [--scan-out FILE] [google benchmark flags]
// --scan-out writes the benchmark's raw 20k-point scan as float32 for bench_lidar.py.
#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <vector>

#include "bench_main.hpp"
#include "omnidp/lidar/livox_packet.hpp"
#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/sim/synthetic_episode.hpp"

using namespace omnidp;

namespace {

const std::vector<float>& scan() {
  static const std::vector<float> s = [] {
    sim::SyntheticEpisodeOptions o;  // 20k rays, 2 cm noise, table scene
    std::mt19937_64 rng(3);
    return sim::synthetic_scan(0, o, rng);
  }();
  return s;
}

// 200 packets of 96 points of one data type, from the scan.
std::vector<std::vector<uint8_t>> packets(uint8_t type) {
  std::vector<std::vector<uint8_t>> out;
  const auto& s = scan();
  for (int k = 0; k < 200; ++k) {
    lidar::LivoxHeader h;
    h.data_type = type;
    h.time_interval = 4800;
    h.udp_cnt = static_cast<uint16_t>(k);
    h.timestamp_ns = 1'000'000'000ull + k * 480'000ull;
    const size_t off = (k * 96 * 3) % (s.size() - 96 * 3);
    out.push_back(lidar::encode_livox_points(h, std::span(s).subspan(off, 96 * 3), {}));
  }
  return out;
}

void BM_LivoxDecode(benchmark::State& state) {
  const auto data = packets(static_cast<uint8_t>(state.range(0)));
  lidar::LivoxDecoder decoder;
  lidar::PointBuffer points;
  points.xyz.reserve(96 * 3 * 200);
  lidar::LivoxHeader h;
  std::optional<lidar::LivoxImuSample> imu;
  for (auto _ : state) {
    points.clear();
    for (const auto& p : data) decoder.decode(p, h, points, imu);
    benchmark::DoNotOptimize(points.xyz.data());
  }
  state.SetItemsProcessed(state.iterations() * 200 * 96);
  state.counters["x_sensor_rate"] =
      benchmark::Counter(200 * 96 / 200000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LivoxDecode)->ArgName("type")->Arg(1)->Arg(2)->Arg(3);

void BM_PrepareFrame(benchmark::State& state) {
  const auto& s = scan();
  lidar::PrepareOptions o;
  std::mt19937_64 rng(1);
  lidar::PreparedFrame out;
  lidar::prepare_frame(s, o, rng, out);
  state.counters["raw_points"] = static_cast<double>(out.num_raw_points);
  state.counters["cropped_points"] = static_cast<double>(out.num_cropped_points);
  for (auto _ : state) {
    lidar::prepare_frame(s, o, rng, out);
    benchmark::DoNotOptimize(out.xyz.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PrepareFrame)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  return omnidp::bench::run_benchmarks(argc, argv, "--scan-out", [](std::ofstream& out) {
    omnidp::bench::write_floats(out, scan());
  });
}
