#pragma once
// Inverse kinematics of one 7-joint arm as a bound-constrained NLP solved with Ipopt:
//   minimise w_p‖p − p*‖² + w_r‖log(R*ᵀR)‖² + w_reg‖q − q_rest‖² + w_s‖q − q_prev‖²
//   subject to the URDF joint limits, in torso_link coordinates.

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "omnidp/robot/arm_kinematics.hpp"

namespace omnidp::teleop {

using robot::ArmVector;

/// How Ipopt gets second derivatives (docs/teleop.md compares them).
enum class IkHessian {
  kGaussNewton,  // 2·(w_p JvᵀJv + w_r JwᵀJw) + 2·(w_reg + w_s)·I: cheap, positive definite
  kFiniteDifference,  // exact Hessian by central differences of the analytic gradient
  kLimitedMemory,     // Ipopt's L-BFGS
};

struct ArmIkOptions {
  double w_position = 50.0;        // weight of ‖p − p*‖² [1/m²]
  double w_rotation = 1.0;         // weight of ‖log(R*ᵀR)‖² [1/rad²]
  double w_regularization = 1e-3;  // weight of ‖q − q_rest‖² [1/rad²]
  double w_smoothness = 0.05;      // weight of ‖q − q_prev‖² (q_prev = last good solution)
  ArmVector q_rest = ArmVector::Zero();              // [rad]
  IkHessian hessian = IkHessian::kFiniteDifference;  // fastest at equal accuracy (measured)
  int max_iterations = 50;
  double max_cpu_time_s = 0.01;             // per solve [s]
  double tolerance = 1e-7;                  // Ipopt's convergence tolerance
  double reached_position_m = 1e-3;         // "reached": position error at most this [m]
  double reached_rotation_rad = 0.0174533;  // ... and rotation error at most this (1°)
  // Ipopt's linear solver, one of kIpoptLinearSolvers: "mumps" (Debian's Ipopt has only MUMPS
  // built in), or an HSL solver that Ipopt loads at run time from libhsl.so on the library path,
  // where a user has one (HSL's licence keeps it out of Debian).
  std::string linear_solver = "mumps";
  // Newton steps of our own from a warm start before Ipopt (0: none): Ipopt then starts at, or
  // next to, the optimum and checks it (docs/teleop.md).
  int predictor_steps = 3;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// ArmIkOptions::linear_solver's choices: Ipopt's names, MUMPS first (the default).
inline const std::vector<std::string> kIpoptLinearSolvers{"mumps", "ma27", "ma57",
                                                          "ma77",  "ma86", "ma97"};

enum class IkStatus {
  kConverged,      // Ipopt converged (the target may still be out of reach: see reached)
  kNotConverged,   // iteration or time cap; the best feasible iterate is returned if sane
  kInvalidTarget,  // non-finite target pose: nothing solved
  kSolverError,    // Ipopt failed or produced a non-finite point
};
const char* to_string(IkStatus s);

struct IkResult {
  ArmVector q = ArmVector::Zero();  // always finite and within the limits
  IkStatus status = IkStatus::kSolverError;
  bool reached = false;  // pose errors within the reached_* tolerances
  bool held = false;     // q is the last good solution (the solve failed)
  int iterations = 0;
  double solve_time_s = 0;
  double position_error_m = 0;
  double rotation_error_rad = 0;
  std::string message;  // why, when not converged/reached
  /// What the episode records as ik_ok: converged and within tolerance.
  bool ok() const { return status == IkStatus::kConverged && reached; }
};

/// One arm's solver. Keeps the last good solution (warm start and smoothness reference).
/// Not thread-safe: one ArmIk per thread (Ipopt's MUMPS is not re-entrant either).
class ArmIk {
 public:
  ArmIk(const robot::ArmChain& chain, const ArmIkOptions& options = {});
  ~ArmIk();
  ArmIk(const ArmIk&) = delete;
  ArmIk& operator=(const ArmIk&) = delete;

  /// Solves for a target pose of the end-effector in torso_link, warm-started from the last
  /// good solution (or `q_start` when given).
  /// A solve without q_start after a previous solve is warm (previous point and multipliers).
  IkResult solve(const Eigen::Isometry3d& torso_T_target, const ArmVector* q_start = nullptr);
  /// Cold solve for an arbitrary target: from q_rest, then from random in-limit starts
  /// (deterministic for `seed`), up to `attempts` solves, until one reaches the target.
  /// Returns the best. Joint limits split the arm's self-motion, hence the restarts.
  IkResult solve_from_anywhere(const Eigen::Isometry3d& torso_T_target, int attempts = 16,
                               uint64_t seed = 1);
  /// Sets the last good solution (e.g. the measured arm when teleop starts); clamped to limits.
  void reset(const ArmVector& q);
  const ArmVector& last_good() const;
  const robot::ArmChain& chain() const;
  const ArmIkOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend std::array<IkResult, 2> solve_both(ArmIk&, ArmIk&, const Eigen::Isometry3d&,
                                            const Eigen::Isometry3d&);
};

/// Both arms in one Ipopt solve: the sum of their objectives over 14 joints, one factorisation
/// per iteration for the two. Ipopt's cost per iteration is mostly fixed, so this takes about as
/// long as one arm's solve (bench/bench_dual_arm_ik: 0.52 of two solves). Each result is what
/// `solve(target)` on that arm would give (its own reached, errors and last good solution); the
/// status, iterations and `solve_time_s` are the one solve's, and its time cap is twice one
/// arm's. Falls back to two `solve` calls where either is not warm yet (its first
/// solve, after `reset`), a target is not finite, or the two differ in Ipopt's settings.
std::array<IkResult, 2> solve_both(ArmIk& left, ArmIk& right, const Eigen::Isometry3d& left_target,
                                   const Eigen::Isometry3d& right_target);

/// The objective and its analytic gradient at q (exposed for tests and benchmarks).
double ik_objective(const robot::ArmChain& chain, const ArmIkOptions& options,
                    const Eigen::Isometry3d& target, const ArmVector& q_prev, const ArmVector& q,
                    ArmVector* gradient);

}  // namespace omnidp::teleop
