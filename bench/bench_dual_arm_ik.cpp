// Both arms in one Ipopt NLP against two per-arm solves (ArmIk), the same targets in the same run
// (one core): does one factorisation of the 14 × 14 system per iteration beat two of 7 × 7?
// The dual problem is this benchmark's own: the sum of both arms' ArmIk objectives
// (teleop::ik_objective, the library's cost and gradient), a block-diagonal Hessian by central
// differences of the gradient, ArmIk's Ipopt settings. Both arms track smooth trajectories at
// 72 Hz (the bundled trace's rate), both moving at every step.
//   bench_dual_arm_ik [STEPS]
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "omnidp/teleop/arm_ik.hpp"

using namespace omnidp;
using Ipopt::Index;
using Ipopt::Number;
using robot::ArmVector;

namespace {

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

using Vec14 = Eigen::Matrix<double, 14, 1>;

class DualProblem : public Ipopt::TNLP {
 public:
  const std::array<robot::ArmChain, 2>* chains = nullptr;
  const teleop::ArmIkOptions* options = nullptr;
  std::array<Eigen::Isometry3d, 2> target;
  Vec14 q_prev = Vec14::Zero(), x_start = Vec14::Zero(), x_best = Vec14::Zero();
  Vec14 z_lower = Vec14::Constant(1e-3), z_upper = Vec14::Constant(1e-3);
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;

  double objective(const Vec14& x, Vec14* g) const {
    double f = 0;
    for (int a = 0; a < 2; ++a) {
      ArmVector ga;
      f += teleop::ik_objective((*chains)[a], *options, target[a], q_prev.segment<7>(7 * a),
                                x.segment<7>(7 * a), g ? &ga : nullptr);
      if (g) g->segment<7>(7 * a) = ga;
    }
    return f;
  }
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& style) override {
    n = 14;
    m = nnz_jac_g = 0;
    nnz_h_lag = 2 * 28;  // two lower triangles of 7 × 7: the arms do not couple
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* lo, Number* hi, Index, Number*, Number*) override {
    for (int a = 0; a < 2; ++a)
      for (int i = 0; i < 7; ++i) {
        lo[7 * a + i] = (*chains)[a].lower[i];
        hi[7 * a + i] = (*chains)[a].upper[i];
      }
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool init_z, Number* zl, Number* zu, Index, bool,
                          Number*) override {
    Eigen::Map<Vec14> x_out(x);
    x_out = x_start;
    if (init_z) {
      Eigen::Map<Vec14> zl_out(zl), zu_out(zu);
      zl_out = z_lower;
      zu_out = z_upper;
    }
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = objective(Eigen::Map<const Vec14>(x), nullptr);
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    Vec14 grad;
    objective(Eigen::Map<const Vec14>(x), &grad);
    Eigen::Map<Vec14> g_out(g);
    g_out = grad;
    return grad.allFinite();
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override {
    return true;
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    int k = 0;
    if (!values) {
      for (int a = 0; a < 2; ++a)
        for (int i = 0; i < 7; ++i)
          for (int j = 0; j <= i; ++j, ++k) {
            rows[k] = 7 * a + i;
            cols[k] = 7 * a + j;
          }
      return true;
    }
    const Vec14 q = Eigen::Map<const Vec14>(x);
    Eigen::Matrix<double, 14, 14> h;
    const double step = 1e-6;
    for (int i = 0; i < 14; ++i) {
      Vec14 qp = q, qm = q, gp, gm;
      qp[i] += step;
      qm[i] -= step;
      objective(qp, &gp);
      objective(qm, &gm);
      h.col(i) = (gp - gm) / (2 * step);
    }
    h = 0.5 * (h + h.transpose()).eval();
    for (int a = 0; a < 2; ++a)
      for (int i = 0; i < 7; ++i)
        for (int j = 0; j <= i; ++j, ++k) values[k] = obj_factor * h(7 * a + i, 7 * a + j);
    return h.allFinite();
  }
  void finalize_solution(Ipopt::SolverReturn s, Index, const Number* x, const Number* zl,
                         const Number* zu, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    x_best = Eigen::Map<const Vec14>(x);
    z_lower = Eigen::Map<const Vec14>(zl).cwiseMax(1e-9);
    z_upper = Eigen::Map<const Vec14>(zu).cwiseMax(1e-9);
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
  const auto targets_at = [&](int k) {
    const double t = k / 72.0;
    std::array<Eigen::Isometry3d, 2> out;
    for (int a = 0; a < 2; ++a) {
      ArmVector q = q0[a];
      const double s = a == 0 ? 1 : -1;
      q[0] += 0.3 * std::sin(t + a);
      q[1] += s * 0.2 * std::cos(0.5 * t);
      q[3] += 0.3 * std::sin(0.7 * t + a);
      q[5] += 0.2 * std::sin(1.3 * t);
      robot::arm_forward(chains[a], q, out[a]);
    }
    return out;
  };

  // Two per-arm solves (what TeleopController runs).
  std::array<std::unique_ptr<teleop::ArmIk>, 2> ik;
  for (int a = 0; a < 2; ++a) {
    ik[a] = std::make_unique<teleop::ArmIk>(chains[a], o);
    ik[a]->reset(q0[a]);
  }
  // One NLP for both, with ArmIk's Ipopt settings (arm_ik.cpp).
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opts = app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetIntegerValue("max_iter", o.max_iterations);
  opts->SetNumericValue("max_cpu_time", 2 * o.max_cpu_time_s);
  opts->SetIntegerValue("min_refinement_steps", 0);
  opts->SetNumericValue("tol", o.tolerance);
  opts->SetNumericValue("acceptable_tol", o.tolerance * 100);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    std::fprintf(stderr, "bench_dual_arm_ik: Ipopt did not initialise\n");
    return 1;
  }
  Ipopt::SmartPtr<DualProblem> dual = new DualProblem();
  dual->chains = &chains;
  dual->options = &o;
  dual->x_start << q0[0], q0[1];
  dual->q_prev = dual->x_start;

  std::vector<double> two_ms, one_ms, two_iters, one_iters, two_err, one_err;
  int two_ok = 0, one_ok = 0;
  using clock = std::chrono::steady_clock;
  for (int k = 0; k < steps; ++k) {
    const auto targets = targets_at(k);
    // Interleaved: the per-arm pair, then the dual problem, on the same targets.
    const auto t0 = clock::now();
    const auto left = ik[0]->solve(targets[0]);
    const auto right = ik[1]->solve(targets[1]);
    const auto t1 = clock::now();
    dual->target = targets;
    const Ipopt::ApplicationReturnStatus s = k == 0 ? app->OptimizeTNLP(dual) : [&] {
      if (k == 1) {  // warm from here on, as ArmIk (its warm-start settings)
        opts->SetStringValue("warm_start_init_point", "yes");
        opts->SetNumericValue("mu_init", 1e-8);
        opts->SetNumericValue("warm_start_bound_push", 1e-9);
        opts->SetNumericValue("warm_start_bound_frac", 1e-9);
        opts->SetNumericValue("warm_start_slack_bound_push", 1e-9);
        opts->SetNumericValue("warm_start_mult_bound_push", 1e-9);
      }
      return app->OptimizeTNLP(dual);
    }();
    const auto t2 = clock::now();
    dual->q_prev = dual->x_start = dual->x_best;
    if (k == 0) continue;  // both cold
    two_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    one_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    two_iters.push_back(left.iterations + right.iterations);
    one_iters.push_back(IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : NAN);
    two_ok += left.ok() && right.ok();
    one_ok += s == Ipopt::Solve_Succeeded || s == Ipopt::Solved_To_Acceptable_Level;
    double err = 0;
    for (int a = 0; a < 2; ++a) {
      Eigen::Isometry3d pose;
      robot::arm_forward(chains[a], dual->x_best.segment<7>(7 * a), pose);
      err = std::max(err, (pose.translation() - targets[a].translation()).norm());
    }
    one_err.push_back(err * 1e3);
    two_err.push_back(std::max(left.position_error_m, right.position_error_m) * 1e3);
  }
  std::printf("both arms tracking at 72 Hz, %zu warm steps, default weights, one core\n",
              two_ms.size());
  std::printf("%-28s %9s %9s %12s %14s %10s\n", "", "median", "p99", "iterations", "pos err p99",
              "converged");
  std::printf("%-28s %6.3f ms %6.3f ms %12.1f %11.3f mm %5d/%zu\n", "two per-arm NLPs (ArmIk)",
              pct(two_ms, 0.5), pct(two_ms, 0.99), pct(two_iters, 0.5), pct(two_err, 0.99), two_ok,
              two_ms.size());
  std::printf("%-28s %6.3f ms %6.3f ms %12.1f %11.3f mm %5d/%zu\n", "one NLP of both arms",
              pct(one_ms, 0.5), pct(one_ms, 0.99), pct(one_iters, 0.5), pct(one_err, 0.99), one_ok,
              one_ms.size());
  std::printf("ratio of medians (one / two): %.2f\n", pct(one_ms, 0.5) / pct(two_ms, 0.5));
  return 0;
}
