// Simulator speed on one core: physics steps/s (G1 + table scene, 2 ms steps) and MID-360 rays/s.
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "omnidp/sim/mujoco_world.hpp"

using namespace omnidp::sim;
using Clock = std::chrono::steady_clock;

int main() {
  World world;
  const int steps = 5000;
  auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) world.step({0.2, 0.0, 0.1});
  const double step_s = std::chrono::duration<double>(Clock::now() - t0).count();
  LidarModel lidar;
  std::mt19937_64 rng(1);
  std::vector<float> xyz;
  const int frames = 20;
  t0 = Clock::now();
  for (int f = 0; f < frames; ++f)
    world.cast_rays(lidar, static_cast<uint64_t>(f) * 20000, 20000, rng, xyz);
  const double ray_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double steps_per_s = steps / step_s, rays_per_s = frames * 20000 / ray_s;
  std::printf("physics: %.0f steps/s (%.1fx the 500 steps/s of real time)\n", steps_per_s,
              steps_per_s / 500);
  std::printf("lidar:   %.2f M rays/s (%.1fx the MID-360's 200k points/s)\n", rays_per_s / 1e6,
              rays_per_s / 2e5);
  std::printf("both:    %.1fx real time (physics + rays, without DDS and UDP)\n",
              1.0 / (500.0 / steps_per_s + 200000.0 / rays_per_s));
  return 0;
}
