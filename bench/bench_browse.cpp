// omnidp view's server side on a long episode: what opening an episode costs (the series the
// page draws, the first frame), a frame while scrubbing, the list entry (omnidp info's summary)
// and its validation. The episode is written once (synthetic, --seconds, default 600: a 10-minute
// recording, ~300 MB) into --dir (default /tmp/omnidp-bench-browse) and kept for the next run.
//   bench_browse [--seconds S] [--dir DIR] [google benchmark flags]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <random>

#include "omnidp/browse/dataset_browser.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"

using namespace omnidp;
namespace fs = std::filesystem;

namespace {
fs::path g_dir = "/tmp/omnidp-bench-browse";
double g_seconds = 600;
std::string g_name;

void write_once() {
  fs::create_directories(g_dir);
  for (const auto& e : fs::directory_iterator(g_dir))
    if (e.path().extension() == ".h5") {
      g_name = e.path().filename().string();
      std::cerr << "bench_browse: using " << e.path() << " (" << fs::file_size(e.path()) / 1e6
                << " MB)\n";
      return;
    }
  sim::SyntheticEpisodeOptions so;
  so.duration_s = g_seconds;
  dataset::EpisodeWriterOptions o;
  o.sync_to_disk = false;
  dataset::EpisodeWriter w(g_dir, robot::RobotModel::g1().joint_names(), o);
  const auto t0 = std::chrono::steady_clock::now();
  sim::write_synthetic_episode(w, so);
  const auto path = w.finalize();
  g_name = path.filename().string();
  std::cerr << "bench_browse: wrote " << path << " (" << fs::file_size(path) / 1e6 << " MB, "
            << g_seconds << " s) in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s\n";
}

// A fresh browser each time: nothing cached, the file opened anew.
void BM_OpenEpisode(benchmark::State& state) {
  for (auto _ : state) {
    browse::DatasetBrowser b(g_dir);
    auto j = b.episode(g_name).dump();
    benchmark::DoNotOptimize(j.data());
    state.counters["json_MB"] = static_cast<double>(j.size()) / 1e6;
  }
}
BENCHMARK(BM_OpenEpisode)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_FirstFrame(benchmark::State& state) {  // a fresh browser: open + frame 0
  for (auto _ : state) {
    browse::DatasetBrowser b(g_dir);
    auto f = b.frame(g_name, 0);
    benchmark::DoNotOptimize(f.data());
  }
}
BENCHMARK(BM_FirstFrame)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_ScrubFrame(benchmark::State& state) {  // the file open: one random frame
  browse::DatasetBrowser b(g_dir);
  const auto n = b.episode(g_name)["frames"]["t_s"].size();
  std::mt19937 rng(1);
  for (auto _ : state) {
    auto f = b.frame(g_name, static_cast<int64_t>(rng() % n));
    benchmark::DoNotOptimize(f.data());
  }
}
BENCHMARK(BM_ScrubFrame)->Unit(benchmark::kMillisecond);

void BM_ListEntry(benchmark::State& state) {  // omnidp info's summary of it
  for (auto _ : state) {
    browse::DatasetBrowser b(g_dir);
    auto j = b.episodes().dump();
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_ListEntry)->Unit(benchmark::kMillisecond)->Iterations(2);
}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) {
      g_seconds = std::atof(argv[++i]);
      continue;
    }
    if (!std::strcmp(argv[i], "--dir") && i + 1 < argc) {
      g_dir = argv[++i];
      continue;
    }
    args.push_back(argv[i]);
  }
  write_once();
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
