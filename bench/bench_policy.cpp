// One policy step (encoder + full DDIM sampler) in C++ on one core; prints ms per step and
// peak memory. usage: bench_policy WEIGHTS [RUNS=30]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "omnidp/inference/policy.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_policy WEIGHTS [RUNS]\n");
    return 2;
  }
  const int runs = argc > 2 ? std::atoi(argv[2]) : 30;
  const auto policy = omnidp::inference::Policy::load(argv[1]);
  const auto& c = policy.config();
  std::mt19937 rng(1);
  std::normal_distribution<float> n01;
  omnidp::inference::Matrix points(c.frames * c.points, 3), noise(c.horizon, c.action_dim);
  for (Eigen::Index i = 0; i < points.size(); ++i) points.data()[i] = 0.5f * n01(rng);
  for (Eigen::Index i = 0; i < noise.size(); ++i) noise.data()[i] = n01(rng);
  std::vector<float> state(c.state_dim, 0.1f);
  std::vector<double> ms, enc;
  for (int r = 0; r < runs + 3; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto g = policy.global_cond(points, state);
    const auto t1 = std::chrono::steady_clock::now();
    const auto a = policy.sample(points, state, noise);
    const auto t2 = std::chrono::steady_clock::now();
    if (r >= 3) {  // warm-up
      enc.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    }
    if (!std::isfinite(a(0, 0)) || !std::isfinite(g[0])) return 1;
  }
  std::sort(ms.begin(), ms.end());
  std::sort(enc.begin(), enc.end());
  // VmHWM: this process's peak (ru_maxrss would carry the parent's across exec).
  double hwm_kb = 0;
  if (FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "VmHWM: %lf kB", &hwm_kb) == 1) break;
    std::fclose(f);
  }
  std::printf(
      "C++ policy step (%d frames x %d points, %d DDIM steps, %zu parameters), one core: median "
      "%.2f ms "
      "(encoder %.2f ms), p90 %.2f ms; peak RSS %.0f MB\n",
      c.frames, c.points, c.inference_steps, policy.parameters(), ms[ms.size() / 2],
      enc[enc.size() / 2], ms[ms.size() * 9 / 10], hwm_kb / 1024.0);
  return 0;
}
