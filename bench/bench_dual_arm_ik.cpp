// Both arms in one Ipopt NLP (teleop::solve_both) against two per-arm solves (ArmIk::solve), the
// same targets in the same run, interleaved (one core): one factorisation of the 14 × 14 system
// per iteration against two of 7 × 7. Both arms track smooth trajectories at 72 Hz (the bundled
// trace's rate), both moving at every step; default weights.
//   bench_dual_arm_ik [STEPS]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "omnidp/teleop/arm_ik.hpp"

using namespace omnidp;
using robot::ArmVector;

namespace {

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

struct Row {
  std::vector<double> ms, iterations, error_mm;
  int ok = 0;
  void print(const char* name) const {
    std::printf("%-30s %6.3f ms %6.3f ms %11.1f %11.3f mm %5d/%zu\n", name, pct(ms, 0.5),
                pct(ms, 0.99), pct(iterations, 0.5), pct(error_mm, 0.99), ok, ms.size());
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 1200;
  const auto& model = robot::RobotModel::g1();
  const std::array<robot::ArmChain, 2> chains{robot::ArmChain::make(model, robot::Arm::kLeft),
                                              robot::ArmChain::make(model, robot::Arm::kRight)};
  const teleop::ArmIkOptions o;
  std::array<ArmVector, 2> q0;
  q0[0] << 0.2, 0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  q0[1] << 0.2, -0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  std::array<std::unique_ptr<teleop::ArmIk>, 2> each, both;
  for (int a = 0; a < 2; ++a) {
    each[a] = std::make_unique<teleop::ArmIk>(chains[a], o);
    both[a] = std::make_unique<teleop::ArmIk>(chains[a], o);
    each[a]->reset(q0[a]);
    both[a]->reset(q0[a]);
  }
  Row two, one;
  using clock = std::chrono::steady_clock;
  const auto ms_since = [](clock::time_point t) {
    return std::chrono::duration<double, std::milli>(clock::now() - t).count();
  };
  for (int k = 0; k < steps; ++k) {
    const double t = k / 72.0;
    std::array<Eigen::Isometry3d, 2> target;
    for (int a = 0; a < 2; ++a) {
      ArmVector q = q0[a];
      q[0] += 0.3 * std::sin(t + a);
      q[1] += (a == 0 ? 0.2 : -0.2) * std::cos(0.5 * t);
      q[3] += 0.3 * std::sin(0.7 * t + a);
      q[5] += 0.2 * std::sin(1.3 * t);
      robot::arm_forward(chains[a], q, target[a]);
    }
    auto t0 = clock::now();
    const auto left = each[0]->solve(target[0]);
    const auto right = each[1]->solve(target[1]);
    const double two_ms = ms_since(t0);
    t0 = clock::now();
    const auto joint = teleop::solve_both(*both[0], *both[1], target[0], target[1]);
    const double one_ms = ms_since(t0);
    if (k == 0) continue;  // the cold first solves (solve_both solves each alone then)
    two.ms.push_back(two_ms);
    two.iterations.push_back(left.iterations + right.iterations);
    two.error_mm.push_back(std::max(left.position_error_m, right.position_error_m) * 1e3);
    two.ok += left.ok() && right.ok();
    one.ms.push_back(one_ms);
    one.iterations.push_back(joint[0].iterations);
    one.error_mm.push_back(std::max(joint[0].position_error_m, joint[1].position_error_m) * 1e3);
    one.ok += joint[0].ok() && joint[1].ok();
  }
  std::printf("both arms tracking at 72 Hz, %zu warm steps, default weights, one core\n",
              two.ms.size());
  std::printf("%-30s %9s %9s %11s %14s %10s\n", "", "median", "p99", "iterations", "pos err p99",
              "both ok");
  two.print("two solves (ArmIk::solve)");
  one.print("one solve (teleop::solve_both)");
  std::printf("ratio of medians (one / two): %.2f\n", pct(one.ms, 0.5) / pct(two.ms, 0.5));
  return 0;
}
