// Episode writing speed and size: the point-cloud layout under each codec, and the full
// EpisodeWriter with realistic streams. Numbers: frames/s, MB/s of raw float32, stored/raw.
//   bench_dataset [--frames-out FILE] [google benchmark flags]
// --frames-out writes the benchmark frames as raw float32 for bench_h5py_write.py.
#include <benchmark/benchmark.h>
#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "bench_main.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/zstd_filter.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"

namespace fs = std::filesystem;
using namespace omnidp::dataset;
using namespace omnidp::sim;

namespace {

constexpr int kFrames = 200;
constexpr size_t kFloatsPerFrame = 4096 * 3;
constexpr double kRawFrameBytes = kFloatsPerFrame * sizeof(float);

// 200 frames of the synthetic table scene, 2 cm range noise, made once.
const std::vector<std::vector<float>>& frames() {
  static const auto data = [] {
    std::vector<std::vector<float>> out;
    SyntheticEpisodeOptions o;
    std::mt19937_64 rng(42);
    for (int k = 0; k < kFrames; ++k) out.push_back(synthetic_frame(k, o, rng).xyz);
    return out;
  }();
  return data;
}

fs::path bench_dir() {
  const fs::path d = fs::temp_directory_path() / "omnidp-bench";
  fs::create_directories(d);
  return d;
}

enum class Codec { kNone, kDeflate4, kZstd1, kZstd3, kZstd9, kScaleOffsetMm };

// The point-cloud dataset exactly as episodes store it: [M, 4096, 3], one frame per chunk.
void BM_PointCloudCodec(benchmark::State& state) {
  register_zstd_filter();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const auto codec = static_cast<Codec>(state.range(0));
  const auto& data = frames();
  const fs::path file = bench_dir() / "codec.h5";
  double stored = 0;
  for (auto _ : state) {
    hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t cur[3] = {0, 4096, 3}, max[3] = {H5S_UNLIMITED, 4096, 3}, chunk[3] = {1, 4096, 3};
    hid_t space = H5Screate_simple(3, cur, max);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 3, chunk);
    unsigned level = 0;
    switch (codec) {
      case Codec::kNone:
        break;
      case Codec::kDeflate4:
        H5Pset_shuffle(dcpl);
        H5Pset_deflate(dcpl, 4);
        break;
      case Codec::kZstd1:
        level = 1;
        break;
      case Codec::kZstd3:
        level = 3;
        break;
      case Codec::kZstd9:
        level = 9;
        break;
      case Codec::kScaleOffsetMm:
        H5Pset_scaleoffset(dcpl, H5Z_SO_FLOAT_DSCALE, 3);
        break;
    }
    if (level) {
      H5Pset_shuffle(dcpl);
      H5Pset_filter(dcpl, kZstdFilterId, H5Z_FLAG_MANDATORY, 1, &level);
    }
    hid_t d = H5Dcreate2(f, "pc", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    hsize_t one[3] = {1, 4096, 3};
    hid_t mem = H5Screate_simple(3, one, nullptr);
    for (int k = 0; k < kFrames; ++k) {
      hsize_t dims[3] = {static_cast<hsize_t>(k + 1), 4096, 3}, start[3] = {hsize_t(k), 0, 0};
      H5Dset_extent(d, dims);
      hid_t fs_ = H5Dget_space(d);
      H5Sselect_hyperslab(fs_, H5S_SELECT_SET, start, nullptr, one, nullptr);
      H5Dwrite(d, H5T_NATIVE_FLOAT, mem, fs_, H5P_DEFAULT, data[k].data());
      H5Sclose(fs_);
    }
    H5Dflush(d);
    stored = static_cast<double>(H5Dget_storage_size(d));
    H5Sclose(mem);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Fclose(f);
  }
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * kFrames * kRawFrameBytes));
  state.counters["stored/raw"] = stored / (kFrames * kRawFrameBytes);
  fs::remove(file);
}
BENCHMARK(BM_PointCloudCodec)
    ->ArgName("codec")
    ->Arg(int(Codec::kNone))
    ->Arg(int(Codec::kDeflate4))
    ->Arg(int(Codec::kZstd1))
    ->Arg(int(Codec::kZstd3))
    ->Arg(int(Codec::kZstd9))
    ->Arg(int(Codec::kScaleOffsetMm))
    ->Unit(benchmark::kMillisecond);

// A whole episode through EpisodeWriter (SWMR, flushes, fsync): 10 Hz frames, 500 Hz proprio,
// 50 Hz commands and teleop (streams=1) or frames alone (streams=0); 200 frames = 20 s.
void BM_EpisodeWriter(benchmark::State& state) {
  const bool mm = state.range(0) == 1;
  const int level = static_cast<int>(state.range(1));
  const bool streams = state.range(2) == 1;  // 0: LiDAR frames only
  const bool compact = state.range(3) == 1;  // finalize writes the compact copy
  const auto& data = frames();
  const fs::path dir = bench_dir() / "episodes";
  double file_bytes = 0, finalize_s = 0;
  for (auto _ : state) {
    fs::remove_all(dir);
    EpisodeWriterOptions o;
    o.zstd_level = level;
    o.lidar_precision = mm ? LidarPrecision::kMillimetre : LidarPrecision::kFloat32;
    o.start_time_ns = 0;
    o.compact_on_finalize = compact;
    EpisodeWriter w(dir, omnidp::robot::RobotModel::g1().joint_names(), o);
    ProprioSample s;
    CommandSample c;
    TeleopSample tp;
    for (int k = 0; k < kFrames; ++k) {
      const int64_t t0 = static_cast<int64_t>(k) * 100'000'000;
      for (int i = 0; streams && i < 50; ++i) {
        s.t_ns = t0 + i * 2'000'000;
        s.q = synthetic_joint_positions(static_cast<double>(s.t_ns) * 1e-9);
        w.append(s);
        if (i % 10 == 0) {
          c.t_ns = tp.t_ns = s.t_ns;
          std::copy(s.q.begin() + 15, s.q.end(), c.q_target.begin());
          w.append(c);
          w.append(tp);
        }
      }
      LidarFrame f;
      f.t_ns = t0 + 50'000'000;
      f.xyz = data[k];
      f.num_raw_points = 20000;
      f.num_cropped_points = 5000;
      w.append(f);
    }
    const auto t_finalize = std::chrono::steady_clock::now();
    const auto path = w.finalize();
    finalize_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_finalize).count();
    file_bytes = static_cast<double>(fs::file_size(path));
  }
  state.SetItemsProcessed(state.iterations() * kFrames);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * kFrames * kRawFrameBytes));
  state.counters["file_MB"] = file_bytes / 1e6;
  state.counters["file/raw_cloud"] = file_bytes / (kFrames * kRawFrameBytes);
  state.counters["finalize_ms"] = 1e3 * finalize_s / static_cast<double>(state.iterations());
  state.counters["x_realtime"] = benchmark::Counter(static_cast<double>(kFrames) / 10.0,
                                                    benchmark::Counter::kIsIterationInvariantRate);
  fs::remove_all(dir);
}
BENCHMARK(BM_EpisodeWriter)
    ->ArgNames({"mm", "zstd", "streams", "compact"})
    ->Args({0, 3, 1, 1})
    ->Args({0, 3, 1, 0})
    ->Args({0, 1, 1, 1})
    ->Args({1, 3, 1, 1})
    ->Args({0, 3, 0, 1})
    ->Unit(benchmark::kMillisecond);

// Opening an episode (file, 24 datasets, SWMR start, writer lock): what start_episode() costs
// the thread that calls it (the teleop control loop).
void BM_EpisodeOpen(benchmark::State& state) {
  const fs::path dir = bench_dir() / "open";
  EpisodeWriterOptions o;
  o.sync_to_disk = state.range(0) == 1;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(dir);
    state.ResumeTiming();
    EpisodeWriter w(dir, omnidp::robot::RobotModel::g1().joint_names(), o);
    benchmark::DoNotOptimize(w.episode_index());
    state.PauseTiming();
    w.finalize();
    state.ResumeTiming();
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_EpisodeOpen)->ArgName("fsync")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  return omnidp::bench::run_benchmarks(argc, argv, "--frames-out", [](std::ofstream& out) {
    for (const auto& f : frames()) omnidp::bench::write_floats(out, f);
  });
}
