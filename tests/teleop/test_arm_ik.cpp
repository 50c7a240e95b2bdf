#include <dlfcn.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "omnidp/teleop/arm_ik.hpp"

using namespace omnidp;
using namespace omnidp::teleop;
using robot::ArmChain;
using robot::ArmVector;

namespace {

ArmVector random_in_limits(const ArmChain& c, std::mt19937& rng) {
  ArmVector q;
  for (int i = 0; i < 7; ++i) q[i] = std::uniform_real_distribution<>(c.lower[i], c.upper[i])(rng);
  return q;
}

// Step k of a smooth 60 Hz wrist trajectory around the pose of q0 (shoulder pitch and elbow).
Eigen::Isometry3d smooth_target(const ArmChain& c, const ArmVector& q0, int k) {
  ArmVector q = q0;
  q[0] += 0.3 * std::sin(k / 60.0);
  q[3] += 0.3 * std::sin(0.7 * k / 60.0);
  Eigen::Isometry3d target;
  robot::arm_forward(c, q, target);
  return target;
}

bool within_limits(const ArmChain& c, const ArmVector& q) {
  return q.allFinite() && (q.array() >= c.lower.array()).all() &&
         (q.array() <= c.upper.array()).all();
}

// Tracking weights: reach the pose; barely any pull to q_rest, no smoothing.
#ifdef OMNIDP_SANITIZED
// A sanitizer build solves ~20x slower: the solver's time cap grows alike (these tests judge
// convergence, not speed: bench_teleop does), and the random-target test takes fewer targets.
constexpr double kSlowdown = 20;
constexpr int kRepetitionDivisor = 10;
#else
constexpr double kSlowdown = 1;
constexpr int kRepetitionDivisor = 1;
#endif

ArmIkOptions tracking() {
  ArmIkOptions o;
  o.w_regularization = 1e-6;
  o.w_smoothness = 0;
  o.max_cpu_time_s *= kSlowdown;
  return o;
}

}  // namespace

TEST(IkObjective, GradientMatchesFiniteDifferences) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kRight);
  std::mt19937 rng(2);
  ArmIkOptions o;
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::Isometry3d target;
    robot::arm_forward(c, random_in_limits(c, rng), target);
    const ArmVector q = random_in_limits(c, rng), q_prev = random_in_limits(c, rng);
    ArmVector g;
    ik_objective(c, o, target, q_prev, q, &g);
    for (int i = 0; i < 7; ++i) {
      ArmVector qp = q, qm = q;
      qp[i] += 1e-6;
      qm[i] -= 1e-6;
      const double fd = (ik_objective(c, o, target, q_prev, qp, nullptr) -
                         ik_objective(c, o, target, q_prev, qm, nullptr)) /
                        2e-6;
      ASSERT_NEAR(g[i], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "joint " << i;
    }
  }
}

TEST(ArmIk, ReachesAtLeast99PercentOfRandomReachableTargets) {
  // 1000 targets for the left arm; the mirror-image right arm gets 300.
  for (robot::Arm arm : {robot::Arm::kLeft, robot::Arm::kRight}) {
    const ArmChain c = ArmChain::make(robot::RobotModel::g1(), arm);
    ArmIk ik(c, tracking());
    std::mt19937 rng(arm == robot::Arm::kLeft ? 10 : 11);
    int reached = 0;
    const int n = (arm == robot::Arm::kLeft ? 1000 : 300) / kRepetitionDivisor;
    for (int t = 0; t < n; ++t) {
      Eigen::Isometry3d target;
      robot::arm_forward(c, random_in_limits(c, rng), target);
      const IkResult r = ik.solve_from_anywhere(target, 16, static_cast<uint64_t>(t));
      ASSERT_TRUE(within_limits(c, r.q));
      if (r.position_error_m <= 1e-3 && r.rotation_error_rad <= M_PI / 180) ++reached;
    }
    EXPECT_GE(reached, n * 99 / 100) << "of " << n << " reachable targets";
  }
}

TEST(ArmIk, TracksASmoothTrajectoryWarmStarted) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  ArmIkOptions o = tracking();
  o.w_smoothness = 0.1;  // the default: also what keeps the redundant direction well posed
  ArmIk ik(c, o);
  ArmVector q0;
  q0 << 0.2, 0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  ik.reset(q0);
  for (int k = 0; k < 120; ++k) {
    const Eigen::Isometry3d target = smooth_target(c, q0, k);
    const IkResult r = ik.solve(target);
    ASSERT_TRUE(r.ok()) << k << ": " << to_string(r.status) << " " << r.message << " "
                        << r.position_error_m << " m";
    if (k > 0) {
      ASSERT_LE(r.iterations, 10);  // warm
    }
  }
}

TEST(ArmIk, UnreachableTargetGivesTheClosestPoseWithinLimits) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  ArmIk ik(c);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 1.5, 0.8, 0.0;  // the arm is about 0.5 m long
  const IkResult r = ik.solve(far);
  EXPECT_FALSE(r.reached);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.held);
  EXPECT_TRUE(within_limits(c, r.q));
  EXPECT_GT(r.position_error_m, 0.5);
  EXPECT_EQ(r.message, "target out of reach: closest pose returned");
}

// The predictor (Newton steps of our own before Ipopt on a warm solve) lands on the optimum that
// Ipopt alone reaches; Ipopt checks it and needs no iteration of its own.
TEST(ArmIk, ThePredictorLandsWhereIpoptConvergesAndIpoptConfirmsIt) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  ArmIkOptions with, without;  // the default weights
  with.max_cpu_time_s *= kSlowdown;
  without.max_cpu_time_s *= kSlowdown;
  ASSERT_GT(with.predictor_steps, 0);
  without.predictor_steps = 0;
  ArmIk predicted(c, with), alone(c, without);
  ArmVector q0;
  q0 << 0.2, 0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  predicted.reset(q0);
  alone.reset(q0);
  int no_ipopt_iteration = 0, no_iteration_alone = 0, warm = 0;
  for (int k = 0; k < 120; ++k) {
    const Eigen::Isometry3d target = smooth_target(c, q0, k);
    const IkResult a = predicted.solve(target), b = alone.solve(target);
    ASSERT_TRUE(a.ok() && b.ok()) << k << ": " << a.message << " / " << b.message;
    EXPECT_LT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-4) << "step " << k;
    if (k == 0) continue;  // cold: no predictor
    ++warm;
    no_ipopt_iteration += a.iterations == 0;
    no_iteration_alone += b.iterations == 0;
  }
  EXPECT_GE(no_ipopt_iteration, warm * 9 / 10) << "of " << warm << " warm solves";
  EXPECT_EQ(no_iteration_alone, 0);
}

// solve_both: one Ipopt solve for both arms gives what a solve per arm gives, warm-started along
// the same trajectories; before a warm start, and for a non-finite target, it solves each alone.
TEST(ArmIk, BothArmsInOneSolveGiveWhatEachSolveGives) {
  const auto& model = robot::RobotModel::g1();
  const std::array<ArmChain, 2> chains{ArmChain::make(model, robot::Arm::kLeft),
                                       ArmChain::make(model, robot::Arm::kRight)};
  ArmIkOptions o;  // the default weights, as teleop solves
  o.max_cpu_time_s *= kSlowdown;
  std::array<ArmVector, 2> q0;
  q0[0] << 0.2, 0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  q0[1] << 0.2, -0.3, 0.0, 0.8, 0.0, 0.0, 0.0;
  std::array<std::unique_ptr<ArmIk>, 2> each, both;
  for (int a = 0; a < 2; ++a) {
    each[a] = std::make_unique<ArmIk>(chains[a], o);
    both[a] = std::make_unique<ArmIk>(chains[a], o);
    each[a]->reset(q0[a]);
    both[a]->reset(q0[a]);
  }
  for (int k = 0; k < 100; ++k) {
    std::array<Eigen::Isometry3d, 2> target;
    for (int a = 0; a < 2; ++a) {
      ArmVector q = q0[a];
      q[0] += (a == 0 ? 0.3 : -0.2) * std::sin(k / 40.0);
      q[3] += 0.3 * std::sin(0.7 * k / 40.0);
      robot::arm_forward(chains[a], q, target[a]);
    }
    const std::array<IkResult, 2> one = solve_both(*both[0], *both[1], target[0], target[1]);
    for (int a = 0; a < 2; ++a) {
      const IkResult alone = each[a]->solve(target[a]);
      ASSERT_TRUE(one[a].ok()) << "step " << k << " arm " << a << ": " << one[a].message;
      ASSERT_TRUE(alone.ok()) << "step " << k << " arm " << a << ": " << alone.message;
      EXPECT_LT((one[a].q - alone.q).cwiseAbs().maxCoeff(), 1e-3) << "step " << k << " arm " << a;
      EXPECT_EQ(both[a]->last_good(), one[a].q);
      if (k == 0) {
        EXPECT_EQ(one[a].iterations, alone.iterations) << "cold: solved alone";
      } else {
        EXPECT_LE(one[a].iterations, 10) << "warm";
      }
    }
    if (k > 0) {
      EXPECT_EQ(one[0].solve_time_s, one[1].solve_time_s) << "one solve for both";
    }
  }
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = NAN;
  Eigen::Isometry3d fine;
  robot::arm_forward(chains[1], both[1]->last_good(), fine);
  const auto held = both[0]->last_good();
  const auto r = solve_both(*both[0], *both[1], bad, fine);
  EXPECT_EQ(r[0].status, IkStatus::kInvalidTarget);
  EXPECT_EQ(r[0].q, held);
  EXPECT_TRUE(r[1].ok());
}

TEST(ArmIk, NonFiniteTargetsHoldTheLastGoodSolution) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kRight);
  ArmIk ik(c, tracking());
  ArmVector q;
  q << 0.1, -0.2, 0.1, 0.9, 0.1, 0.1, 0.1;
  Eigen::Isometry3d target;
  robot::arm_forward(c, q, target);
  const IkResult good = ik.solve_from_anywhere(target);
  ASSERT_TRUE(good.ok()) << good.message << " " << good.position_error_m;
  Eigen::Isometry3d bad = target;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const IkResult r = ik.solve(bad);
  EXPECT_EQ(r.status, IkStatus::kInvalidTarget);
  EXPECT_TRUE(r.held);
  EXPECT_EQ(r.q, good.q);
  EXPECT_EQ(ik.last_good(), good.q);
}

TEST(ArmIk, LimitsAreNeverViolatedEvenWhenTheTargetPullsPastThem) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  ArmIk ik(c, tracking());
  std::mt19937 rng(5);
  for (int t = 0; t < 100; ++t) {
    // Targets made with joints beyond their limits: reachable only by leaving them.
    ArmVector q = random_in_limits(c, rng);
    q[3] = c.upper[3] + 0.4;
    Eigen::Isometry3d target;
    robot::arm_forward(c, q, target);
    const IkResult r = ik.solve(target);
    ASSERT_TRUE(within_limits(c, r.q)) << t;
  }
}

TEST(ArmIkOptions, ValidateNamesTheField) {
  ArmIkOptions o;
  o.w_position = 0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("w_position"), std::string::npos);
  }
}

// An HSL linear solver is Ipopt's to load from libhsl.so: where there is none (Debian ships
// none) the solver says so at construction, naming the library; where there is one, it solves.
// An unknown name is refused naming the choices.
TEST(ArmIk, AnHslLinearSolverIsLoadedOrRefusedAtStart) {
  const ArmChain c = ArmChain::make(robot::RobotModel::g1(), robot::Arm::kLeft);
  ArmIkOptions o = tracking();
  o.linear_solver = "ma27";
  void* hsl = dlopen("libhsl.so", RTLD_LAZY);
  if (hsl == nullptr) {
    try {
      ArmIk ik(c, o);
      FAIL() << "no libhsl.so here, and yet ma27 was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("libhsl.so"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("ma27"), std::string::npos) << e.what();
    }
  } else {
    dlclose(hsl);
    ArmIk ik(c, o);
    Eigen::Isometry3d target;
    robot::arm_forward(c, ArmVector((c.lower + c.upper) / 2), target);
    EXPECT_TRUE(ik.solve(target).reached);
  }
  o.linear_solver = "ma28";
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("linear_solver must be one of mumps, ma27"),
              std::string::npos)
        << e.what();
  }
}
