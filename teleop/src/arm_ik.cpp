#include "omnidp/teleop/arm_ik.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

namespace omnidp::teleop {

using Ipopt::Index;
using Ipopt::Number;
using robot::ArmChain;
using robot::ArmJacobian;

const char* to_string(IkStatus s) {
  switch (s) {
    case IkStatus::kConverged:
      return "converged";
    case IkStatus::kNotConverged:
      return "not converged";
    case IkStatus::kInvalidTarget:
      return "invalid target";
    case IkStatus::kSolverError:
      return "solver error";
  }
  return "?";
}

void ArmIkOptions::validate() const {
  auto bad = [](const char* what) { throw std::invalid_argument(what); };
  if (!(w_position > 0)) bad("w_position must be > 0");
  if (!(w_rotation >= 0)) bad("w_rotation must be >= 0");
  if (!(w_regularization >= 0)) bad("w_regularization must be >= 0");
  if (!(w_smoothness >= 0)) bad("w_smoothness must be >= 0");
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (predictor_steps < 0 || predictor_steps > 10) bad("predictor_steps must be in [0, 10]");
  if (!(max_cpu_time_s > 0)) bad("max_cpu_time_s must be > 0");
  if (!(tolerance > 0)) bad("tolerance must be > 0");
  if (!q_rest.allFinite()) bad("q_rest must be finite");
  if (std::find(kIpoptLinearSolvers.begin(), kIpoptLinearSolvers.end(), linear_solver) ==
      kIpoptLinearSolvers.end()) {
    std::string choices;
    for (const auto& name : kIpoptLinearSolvers) choices += (choices.empty() ? "" : ", ") + name;
    throw std::invalid_argument("linear_solver must be one of " + choices + "; got '" +
                                linear_solver + "'");
  }
}

namespace {

// Rotation error vector log(R*ᵀR) (axis · angle, in the target frame).
Eigen::Vector3d rotation_error(const Eigen::Matrix3d& target, const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(target.transpose() * r);
  return aa.axis() * aa.angle();
}

struct Terms {
  double f = 0;
  ArmVector grad;
  ArmJacobian jac;
};

Terms evaluate(const ArmChain& c, const ArmIkOptions& o, const Eigen::Isometry3d& target,
               const ArmVector& q_prev, const ArmVector& q) {
  Terms t;
  Eigen::Isometry3d pose;
  arm_forward(c, q, pose, &t.jac);
  const Eigen::Vector3d ep = pose.translation() - target.translation();
  const Eigen::Vector3d theta = rotation_error(target.linear(), pose.linear());
  const ArmVector dr = q - o.q_rest, ds = q - q_prev;
  t.f = o.w_position * ep.squaredNorm() + o.w_rotation * theta.squaredNorm() +
        o.w_regularization * dr.squaredNorm() + o.w_smoothness * ds.squaredNorm();
  // d‖θ‖²/dq = 2 (R* θ)ᵀ Jw: θ is an eigenvector of the SO(3) Jacobians, so they drop out.
  t.grad = 2 * o.w_position * t.jac.topRows<3>().transpose() * ep +
           2 * o.w_rotation * t.jac.bottomRows<3>().transpose() * (target.linear() * theta) +
           2 * o.w_regularization * dr + 2 * o.w_smoothness * ds;
  return t;
}

// The objective's Hessian at q: exact, by central differences of the analytic gradient, or its
// Gauss-Newton approximation (IkHessian).
Eigen::Matrix<double, 7, 7> objective_hessian(const ArmChain& c, const ArmIkOptions& o,
                                              const Eigen::Isometry3d& target,
                                              const ArmVector& q_prev, const ArmVector& q) {
  Eigen::Matrix<double, 7, 7> h;
  if (o.hessian == IkHessian::kFiniteDifference) {
    const double step = 1e-6;
    for (int i = 0; i < 7; ++i) {
      ArmVector qp = q, qm = q;
      qp[i] += step;
      qm[i] -= step;
      h.col(i) =
          (evaluate(c, o, target, q_prev, qp).grad - evaluate(c, o, target, q_prev, qm).grad) /
          (2 * step);
    }
    return 0.5 * (h + h.transpose());
  }
  const Terms t = evaluate(c, o, target, q_prev, q);
  h = 2 * o.w_position * t.jac.topRows<3>().transpose() * t.jac.topRows<3>() +
      2 * o.w_rotation * t.jac.bottomRows<3>().transpose() * t.jac.bottomRows<3>();
  h.diagonal().array() += 2 * (o.w_regularization + o.w_smoothness);
  return h;
}

// Newton steps on the objective from a warm start, clamped to the limits, each kept only where
// the Hessian is positive definite and the objective falls: after a small move of the target
// they land on the optimum, and Ipopt — which still decides the result — finds the start
// converged at its first check, without a factorisation.
ArmVector predict(const ArmChain& c, const ArmIkOptions& o, const Eigen::Isometry3d& target,
                  const ArmVector& q_prev, ArmVector q) {
  for (int s = 0; s < o.predictor_steps; ++s) {
    const Terms t = evaluate(c, o, target, q_prev, q);
    const Eigen::LDLT<Eigen::Matrix<double, 7, 7>> ldlt(objective_hessian(c, o, target, q_prev, q));
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all()) break;
    const ArmVector next = (q - ldlt.solve(t.grad)).cwiseMax(c.lower).cwiseMin(c.upper);
    if (!next.allFinite() || !(evaluate(c, o, target, q_prev, next).f < t.f)) break;
    q = next;
  }
  return q;
}

// One arm's NLP, or both arms' in one (the objective is their sum; the Hessian block-diagonal):
// Ipopt's cost per iteration is mostly fixed, so one solve of both is about the price of one arm's
// (bench/bench_dual_arm_ik). Entries 7a..7a+6 of the vectors belong to arm a.
using Stacked = Eigen::Matrix<double, 14, 1>;

class IkProblem : public Ipopt::TNLP {
 public:
  int arms = 1;
  std::array<const ArmChain*, 2> chain{};
  std::array<const ArmIkOptions*, 2> options{};  // per arm (q_rest); Ipopt's settings: arm 0's
  std::array<Eigen::Isometry3d, 2> target{Eigen::Isometry3d::Identity(),
                                          Eigen::Isometry3d::Identity()};
  Stacked q_prev = Stacked::Zero(), q_start = Stacked::Zero(), q_best = Stacked::Zero();
  Stacked z_lower = Stacked::Constant(1e-3), z_upper = Stacked::Constant(1e-3);
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;
  bool finalized = false;

  int n() const { return 7 * arms; }
  Terms arm_terms(int a, const Number* x) const {
    return evaluate(*chain[a], *options[a], target[a], q_prev.segment<7>(7 * a),
                    Eigen::Map<const ArmVector>(x + 7 * a));
  }

  bool get_nlp_info(Index& n_vars, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n_vars = n();
    m = 0;
    nnz_jac_g = 0;
    nnz_h_lag = 28 * arms;  // lower triangle of 7 × 7 per arm
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number*, Number*) override {
    for (int a = 0; a < arms; ++a)
      for (int i = 0; i < 7; ++i) {
        x_l[7 * a + i] = chain[a]->lower[i];
        x_u[7 * a + i] = chain[a]->upper[i];
      }
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool init_z, Number* z_l, Number* z_u, Index,
                          bool, Number*) override {
    for (int i = 0; i < n(); ++i) x[i] = q_start[i];
    if (init_z)
      for (int i = 0; i < n(); ++i) {
        z_l[i] = z_lower[i];
        z_u[i] = z_upper[i];
      }
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = 0;
    for (int a = 0; a < arms; ++a) f += arm_terms(a, x).f;
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    bool finite = true;
    for (int a = 0; a < arms; ++a) {
      const Terms t = arm_terms(a, x);
      Eigen::Map<ArmVector> out(g + 7 * a);
      out = t.grad;
      finite = finite && t.grad.allFinite();
    }
    return finite;
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override {
    return true;
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    int k = 0;
    if (!values) {
      for (int a = 0; a < arms; ++a)
        for (int i = 0; i < 7; ++i)
          for (int j = 0; j <= i; ++j, ++k) {
            rows[k] = 7 * a + i;
            cols[k] = 7 * a + j;
          }
      return true;
    }
    bool finite = true;
    for (int a = 0; a < arms; ++a) {
      const ArmVector q = Eigen::Map<const ArmVector>(x + 7 * a);
      const ArmVector prev = q_prev.segment<7>(7 * a);
      const Eigen::Matrix<double, 7, 7> h =
          objective_hessian(*chain[a], *options[a], target[a], prev, q);
      for (int i = 0; i < 7; ++i)
        for (int j = 0; j <= i; ++j, ++k) values[k] = obj_factor * h(i, j);
      finite = finite && h.allFinite();
    }
    return finite;
  }
  void finalize_solution(Ipopt::SolverReturn s, Index, const Number* x, const Number* z_l,
                         const Number* z_u, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    for (int i = 0; i < n(); ++i) {
      q_best[i] = x[i];
      // Bound multipliers seed the next (warm) solve.
      z_lower[i] = std::max(z_l[i], 1e-9);
      z_upper[i] = std::max(z_u[i], 1e-9);
    }
    finalized = true;
  }
};

// A few damped least-squares steps on the pose error, clamped to the limits: a cheap seed that
// puts Ipopt's cold solves next to the optimum (Ipopt still decides the result).
ArmVector seed_towards(const ArmChain& c, const Eigen::Isometry3d& target, ArmVector q) {
  double lambda = 1e-2;
  Eigen::Isometry3d pose;
  ArmJacobian j;
  for (int it = 0; it < 30; ++it) {
    arm_forward(c, q, pose, &j);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = pose.translation() - target.translation();
    e.tail<3>() = target.linear() * rotation_error(target.linear(), pose.linear());
    e.tail<3>() *= 0.2;  // metres vs radians: about the arm's reach
    if (e.norm() < 1e-6) break;
    ArmJacobian jw = j;
    jw.bottomRows<3>() *= 0.2;
    const Eigen::Matrix<double, 7, 7> a =
        jw.transpose() * jw + lambda * Eigen::Matrix<double, 7, 7>::Identity();
    const ArmVector step = -a.ldlt().solve(jw.transpose() * e);
    const ArmVector next = (q + step).cwiseMax(c.lower).cwiseMin(c.upper);
    Eigen::Isometry3d next_pose;
    arm_forward(c, next, next_pose);
    Eigen::Matrix<double, 6, 1> en;
    en.head<3>() = next_pose.translation() - target.translation();
    en.tail<3>() = 0.2 * rotation_error(target.linear(), next_pose.linear());
    if (en.norm() < e.norm()) {
      q = next;
      lambda = std::max(lambda * 0.5, 1e-6);
    } else {
      lambda *= 4;
    }
  }
  return q;
}

}  // namespace

double ik_objective(const ArmChain& chain, const ArmIkOptions& options,
                    const Eigen::Isometry3d& target, const ArmVector& q_prev, const ArmVector& q,
                    ArmVector* gradient) {
  const Terms t = evaluate(chain, options, target, q_prev, q);
  if (gradient) *gradient = t.grad;
  return t.f;
}

namespace {

// An Ipopt application with the IK's settings (the per-solve ones are set in solve()).
Ipopt::SmartPtr<Ipopt::IpoptApplication> make_ipopt(const ArmIkOptions& options) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto opts = app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetIntegerValue("max_iter", options.max_iterations);
  opts->SetNumericValue("max_cpu_time", options.max_cpu_time_s);
  // One back-solve per step, refined only when its residual asks for it (a MUMPS solve less
  // per iteration; the accuracy table is unchanged).
  opts->SetIntegerValue("min_refinement_steps", 0);
  opts->SetNumericValue("tol", options.tolerance);
  opts->SetNumericValue("acceptable_tol", options.tolerance * 100);
  // Warm starts reuse the previous primal point and bound multipliers with a tiny barrier, so a
  // tracking solve takes 2-3 iterations; these values only apply when warm (see solve()).
  opts->SetNumericValue("warm_start_bound_push", 1e-9);
  opts->SetNumericValue("warm_start_bound_frac", 1e-9);
  opts->SetNumericValue("warm_start_slack_bound_push", 1e-9);
  opts->SetNumericValue("warm_start_mult_bound_push", 1e-9);
  if (options.hessian == IkHessian::kLimitedMemory)
    opts->SetStringValue("hessian_approximation", "limited-memory");
  if (!opts->SetStringValue("linear_solver", options.linear_solver))
    throw std::invalid_argument("Ipopt does not know the linear solver '" + options.linear_solver +
                                "'");
  if (app->Initialize() != Ipopt::Solve_Succeeded)
    throw std::runtime_error("Ipopt: could not initialize the IK solver");
  return app;
}

// Sets the per-solve options for a warm or a cold solve of `arms` arms.
void set_solve_options(Ipopt::IpoptApplication& app, const ArmIkOptions& o, bool warm, int arms) {
  auto opts = app.Options();
  opts->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
  opts->SetNumericValue("mu_init", warm ? 1e-8 : 0.1);
  opts->SetIntegerValue("max_iter", warm ? o.max_iterations : 4 * o.max_iterations);
  opts->SetNumericValue("max_cpu_time", arms * (warm ? o.max_cpu_time_s : 10 * o.max_cpu_time_s));
}

}  // namespace

struct ArmIk::Impl {
  ArmChain chain;
  ArmIkOptions options;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<IkProblem> problem;
  // Both arms in one NLP (solve_both, made at its first use on the left arm's solver).
  Ipopt::SmartPtr<Ipopt::IpoptApplication> dual_app;
  Ipopt::SmartPtr<IkProblem> dual_problem;
  ArmVector last_good = ArmVector::Zero();
  bool have_multipliers = false;  // a previous solve left multipliers for a warm start

  ArmVector clamp(const ArmVector& q) const {
    return q.cwiseMax(chain.lower).cwiseMin(chain.upper);
  }
  // The result of an Ipopt solve whose point for this arm is `q_best`, against `target`;
  // keeps it as the last good solution when usable.
  IkResult judge(Ipopt::ApplicationReturnStatus st, bool finalized, const ArmVector& q_best,
                 const Eigen::Isometry3d& target, int iterations) {
    IkResult r;
    r.iterations = iterations;
    const bool converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
    const bool capped =
        st == Ipopt::Maximum_Iterations_Exceeded || st == Ipopt::Maximum_CpuTime_Exceeded;
    if (!finalized || !q_best.allFinite() || (!converged && !capped)) {
      r.q = last_good;
      r.held = true;
      r.status = IkStatus::kSolverError;
      r.message = "Ipopt returned status " + std::to_string(static_cast<int>(st));
      return r;
    }
    // Ipopt may relax bounds by ~1e-8: the result we hand out is within the limits exactly.
    r.q = clamp(q_best);
    r.status = converged ? IkStatus::kConverged : IkStatus::kNotConverged;
    Eigen::Isometry3d pose;
    arm_forward(chain, r.q, pose);
    r.position_error_m = (pose.translation() - target.translation()).norm();
    r.rotation_error_rad = rotation_error(target.linear(), pose.linear()).norm();
    r.reached = r.position_error_m <= options.reached_position_m &&
                r.rotation_error_rad <= options.reached_rotation_rad;
    if (!converged)
      r.message = st == Ipopt::Maximum_CpuTime_Exceeded ? "time cap" : "iteration cap";
    else if (!r.reached)
      r.message = "target out of reach: closest pose returned";
    last_good = r.q;
    have_multipliers = true;
    return r;
  }
};

ArmIk::ArmIk(const ArmChain& chain, const ArmIkOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& m = *impl_;
  m.chain = chain;
  m.options = options;
  m.app = make_ipopt(options);
  m.problem = new IkProblem();
  m.problem->chain[0] = &m.chain;
  m.problem->options[0] = &m.options;
  m.last_good = m.clamp(options.q_rest);
  // An HSL solver is loaded at the first solve: try one now, so that a missing library is said
  // at start, not as a held arm in the middle of a session.
  if (options.linear_solver != "mumps") {
    Eigen::Isometry3d rest_pose;
    arm_forward(m.chain, m.last_good, rest_pose);
    const IkResult probe = solve(rest_pose, &m.last_good);
    if (probe.status == IkStatus::kSolverError)
      throw std::runtime_error(
          "Ipopt could not solve with the linear solver '" + options.linear_solver + "' (" +
          probe.message +
          "): Ipopt loads HSL solvers from libhsl.so on the library path (LD_LIBRARY_PATH); "
          "Debian ships none (the default, mumps, needs nothing)");
    m.last_good = m.clamp(options.q_rest);
    m.have_multipliers = false;
  }
}

ArmIk::~ArmIk() = default;

namespace {

// A target as the problem uses it: orthonormalised, so a slightly non-orthogonal rotation does
// not bias the log map.
Eigen::Isometry3d orthonormal(const Eigen::Isometry3d& target) {
  Eigen::Isometry3d t = target;
  t.linear() = Eigen::Quaterniond(target.linear()).normalized().toRotationMatrix();
  return t;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

IkResult invalid_target(const ArmVector& held) {
  IkResult r;
  r.q = held;
  r.held = true;
  r.status = IkStatus::kInvalidTarget;
  r.message = "target pose is not finite";
  return r;
}

}  // namespace

IkResult ArmIk::solve(const Eigen::Isometry3d& target, const ArmVector* q_start) {
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  if (!target.matrix().allFinite()) {
    IkResult r = invalid_target(m.last_good);
    r.solve_time_s = seconds_since(t0);
    return r;
  }
  IkProblem& p = *m.problem;
  p.target[0] = orthonormal(target);
  p.q_prev.head<7>() = m.last_good;
  p.q_start.head<7>() = m.clamp(q_start && q_start->allFinite() ? *q_start : m.last_good);
  p.finalized = false;
  // Warm: continue from the last good solution with its multipliers. Cold: seed with a few
  // damped least-squares steps, then Ipopt from its default barrier, with a larger budget.
  const bool warm = m.have_multipliers && q_start == nullptr;
  p.q_start.head<7>() = warm ? predict(m.chain, m.options, p.target[0], m.last_good, m.last_good)
                             : seed_towards(m.chain, p.target[0], p.q_start.head<7>());
  set_solve_options(*m.app, m.options, warm, 1);
  const Ipopt::ApplicationReturnStatus st = m.app->OptimizeTNLP(m.problem);
  const auto stats = m.app->Statistics();
  IkResult r = m.judge(st, p.finalized, p.q_best.head<7>(), p.target[0],
                       Ipopt::IsValid(stats) ? stats->IterationCount() : 0);
  r.solve_time_s = seconds_since(t0);
  return r;
}

std::array<IkResult, 2> solve_both(ArmIk& left, ArmIk& right, const Eigen::Isometry3d& left_target,
                                   const Eigen::Isometry3d& right_target) {
  ArmIk::Impl& l = *left.impl_;
  ArmIk::Impl& r = *right.impl_;
  const ArmIkOptions &lo = l.options, &ro = r.options;
  const bool same_settings = lo.hessian == ro.hessian && lo.linear_solver == ro.linear_solver &&
                             lo.max_iterations == ro.max_iterations &&
                             lo.max_cpu_time_s == ro.max_cpu_time_s && lo.tolerance == ro.tolerance;
  if (&l == &r || !l.have_multipliers || !r.have_multipliers || !same_settings ||
      !left_target.matrix().allFinite() || !right_target.matrix().allFinite())
    return {left.solve(left_target), right.solve(right_target)};
  const auto t0 = std::chrono::steady_clock::now();
  if (!Ipopt::IsValid(l.dual_app)) {
    l.dual_app = make_ipopt(lo);
    l.dual_problem = new IkProblem();
    l.dual_problem->arms = 2;
  }
  IkProblem& p = *l.dual_problem;
  p.chain = {&l.chain, &r.chain};
  p.options = {&lo, &ro};
  p.target = {orthonormal(left_target), orthonormal(right_target)};
  p.q_prev << l.last_good, r.last_good;
  p.q_start << predict(l.chain, lo, p.target[0], l.last_good, l.last_good),
      predict(r.chain, ro, p.target[1], r.last_good, r.last_good);
  // Each arm's multipliers from its own last solve, whichever problem it was.
  p.z_lower << l.problem->z_lower.head<7>(), r.problem->z_lower.head<7>();
  p.z_upper << l.problem->z_upper.head<7>(), r.problem->z_upper.head<7>();
  p.finalized = false;
  set_solve_options(*l.dual_app, lo, true, 2);
  const Ipopt::ApplicationReturnStatus st = l.dual_app->OptimizeTNLP(l.dual_problem);
  const auto stats = l.dual_app->Statistics();
  const int iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : 0;
  std::array<IkResult, 2> out{
      l.judge(st, p.finalized, p.q_best.head<7>(), p.target[0], iterations),
      r.judge(st, p.finalized, p.q_best.tail<7>(), p.target[1], iterations)};
  if (p.finalized) {  // the single-arm problems warm-start from these multipliers next
    l.problem->z_lower.head<7>() = p.z_lower.head<7>();
    l.problem->z_upper.head<7>() = p.z_upper.head<7>();
    r.problem->z_lower.head<7>() = p.z_lower.tail<7>();
    r.problem->z_upper.head<7>() = p.z_upper.tail<7>();
  }
  const double seconds = seconds_since(t0);
  for (IkResult& result : out) result.solve_time_s = seconds;
  return out;
}

IkResult ArmIk::solve_from_anywhere(const Eigen::Isometry3d& target, int attempts, uint64_t seed) {
  Impl& m = *impl_;
  const ArmVector keep = m.last_good;
  std::mt19937_64 rng(seed);
  IkResult best;
  double best_cost = INFINITY, total_time = 0;
  for (int a = 0; a < std::max(1, attempts); ++a) {
    ArmVector start = m.options.q_rest;
    if (a > 0)
      for (int i = 0; i < 7; ++i)
        start[i] = std::uniform_real_distribution<double>(m.chain.lower[i], m.chain.upper[i])(rng);
    m.last_good = keep;  // the same smoothness reference for every attempt
    IkResult r = solve(target, &start);
    total_time += r.solve_time_s;
    if (r.status == IkStatus::kInvalidTarget) return r;
    const double cost = r.position_error_m * m.options.w_position + r.rotation_error_rad;
    if (!r.held && (cost < best_cost || (r.ok() && !best.ok()))) {
      best = r;
      best_cost = cost;
    }
    if (best.ok()) break;
  }
  if (best_cost == INFINITY) {
    best.q = keep;
    best.held = true;
    best.status = IkStatus::kSolverError;
    best.message = "no attempt produced a usable solution";
  }
  best.solve_time_s = total_time;
  m.last_good = best.q;
  return best;
}

void ArmIk::reset(const ArmVector& q) {
  if (!q.allFinite()) return;
  impl_->last_good = impl_->clamp(q);
  impl_->have_multipliers = false;  // the next solve starts cold from q
}
const ArmVector& ArmIk::last_good() const { return impl_->last_good; }
const ArmChain& ArmIk::chain() const { return impl_->chain; }
const ArmIkOptions& ArmIk::options() const { return impl_->options; }

}  // namespace omnidp::teleop
