// Arm IK benchmark (one core): warm-started tracking of a smooth 60 Hz wrist trajectory per
// Hessian mode, cold-start solves of random reachable targets, and an accuracy table.
//   bench_teleop [COLD_TARGETS]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "omnidp/teleop/arm_ik.hpp"

using namespace omnidp;
using teleop::ArmIk;
using teleop::ArmIkOptions;
using teleop::IkHessian;

namespace {

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

const char* name(IkHessian h) {
  switch (h) {
    case IkHessian::kGaussNewton:
      return "Gauss-Newton";
    case IkHessian::kFiniteDifference:
      return "exact (FD of gradient)";
    case IkHessian::kLimitedMemory:
      return "L-BFGS";
  }
  return "?";
}

}  // namespace

int main(int argc, char** argv) {
  const int cold_targets = argc > 1 ? std::atoi(argv[1]) : 300;
  const auto chain = robot::ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);

  std::printf(
      "warm-started tracking, smooth wrist trajectory at 60 Hz, 1200 steps, default weights\n");
  std::printf("%-34s %9s %9s %7s %9s %12s %12s\n", "Hessian", "median", "p99", "iters", "converged",
              "pos err p99", "rot err p99");
  struct Mode {
    IkHessian hessian;
    int predictor_steps;
  };
  const int steps = ArmIkOptions{}.predictor_steps;  // the default
  for (const Mode mode :
       {Mode{IkHessian::kFiniteDifference, steps}, Mode{IkHessian::kFiniteDifference, 0},
        Mode{IkHessian::kGaussNewton, steps}, Mode{IkHessian::kLimitedMemory, steps}}) {
    const IkHessian h = mode.hessian;
    ArmIkOptions o;
    o.hessian = h;
    o.predictor_steps = mode.predictor_steps;
    ArmIk ik(chain, o);
    robot::ArmVector q0;
    q0 << 0.2, 0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
    ik.reset(q0);
    std::vector<double> ms, iters, pos, rot;
    int converged = 0;
    for (int k = 0; k < 1200; ++k) {
      const double t = k / 60.0;
      robot::ArmVector q = q0;
      q[0] += 0.3 * std::sin(t);
      q[1] += 0.2 * std::cos(0.5 * t);
      q[3] += 0.3 * std::sin(0.7 * t);
      q[5] += 0.2 * std::sin(1.3 * t);
      Eigen::Isometry3d target;
      robot::arm_forward(chain, q, target);
      const auto r = ik.solve(target);
      if (k == 0) continue;  // the cold first solve
      ms.push_back(r.solve_time_s * 1e3);
      iters.push_back(r.iterations);
      pos.push_back(r.position_error_m * 1e3);
      rot.push_back(r.rotation_error_rad * 180 / M_PI);
      converged += r.status == teleop::IkStatus::kConverged;
    }
    const std::string label =
        std::string(name(h)) + (mode.predictor_steps ? ", predictor" : ", no predictor");
    std::printf("%-34s %6.3f ms %6.3f ms %7.1f %5d/%zu %9.3f mm %10.3f deg\n", label.c_str(),
                pct(ms, 0.5), pct(ms, 0.99), pct(iters, 0.5), converged, ms.size(), pct(pos, 0.99),
                pct(rot, 0.99));
  }

  std::printf(
      "\ncold start (q_rest, then random restarts), %d random reachable targets, tracking "
      "weights (w_reg 1e-6, w_s 0)\n",
      cold_targets);
  ArmIkOptions o;
  o.w_regularization = 1e-6;
  o.w_smoothness = 0;
  ArmIk ik(chain, o);
  std::mt19937 rng(7);
  std::vector<double> ms, pos_mm, rot_deg;
  for (int t = 0; t < cold_targets; ++t) {
    robot::ArmVector q;
    for (int i = 0; i < 7; ++i)
      q[i] = std::uniform_real_distribution<>(chain.lower[i], chain.upper[i])(rng);
    Eigen::Isometry3d target;
    robot::arm_forward(chain, q, target);
    const auto r = ik.solve_from_anywhere(target, 16, static_cast<uint64_t>(t));
    ms.push_back(r.solve_time_s * 1e3);
    pos_mm.push_back(r.position_error_m * 1e3);
    rot_deg.push_back(r.rotation_error_rad * 180 / M_PI);
  }
  std::printf("  time median %.2f ms, p90 %.2f ms, p99 %.2f ms\n", pct(ms, 0.5), pct(ms, 0.9),
              pct(ms, 0.99));
  std::printf("  accuracy: %-14s %s\n", "within", "share of targets");
  for (auto [mm, deg] : {std::pair{0.1, 0.1}, std::pair{1.0, 1.0}, std::pair{5.0, 5.0}}) {
    int n = 0;
    for (size_t i = 0; i < pos_mm.size(); ++i) n += pos_mm[i] <= mm && rot_deg[i] <= deg;
    std::printf("            %4.1f mm, %4.1f deg  %6.1f %%\n", mm, deg, 100.0 * n / pos_mm.size());
  }
  return 0;
}
