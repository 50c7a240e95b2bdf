// The robot model's per-command work (one core): forward kinematics of the 43-joint G1 and the
// gravity feed-forward that the teleop controller and RobotLink compute for every arm command.
//   bench_robot_model [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <vector>

#include "omnidp/robot/robot_link.hpp"
#include "omnidp/robot/robot_model.hpp"

using namespace omnidp::robot;

namespace {

// A pose with every joint away from zero, so no rotation is the identity.
std::vector<double> some_pose(const RobotModel& model) {
  std::vector<double> q(model.joints().size());
  for (size_t j = 0; j < q.size(); ++j) q[j] = 0.1 * std::sin(0.7 * static_cast<double>(j) + 0.3);
  return q;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const auto& model = RobotModel::g1();
  const auto q = some_pose(model);
  KinematicsData data;
  for (auto _ : state) {
    forward_kinematics(model, q, data);
    benchmark::DoNotOptimize(data.root_T_link.data());
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_GravityTorques(benchmark::State& state) {
  const auto& model = RobotModel::g1();
  const auto q = some_pose(model);
  KinematicsData data;
  for (auto _ : state) {
    auto tau = gravity_torques(model, q, data);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK(BM_GravityTorques);

// The same into a caller's array: no allocation once the workspace is warm.
void BM_GravityTorquesIntoSpan(benchmark::State& state) {
  const auto& model = RobotModel::g1();
  const auto q = some_pose(model);
  KinematicsData data;
  std::vector<double> tau(q.size());
  for (auto _ : state) {
    gravity_torques(model, q, data, tau);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK(BM_GravityTorquesIntoSpan);

// What the teleop controller does per command: the arms' feed-forward at their targets.
void BM_SetGravityFeedforward(benchmark::State& state) {
  const auto& model = RobotModel::g1();
  const auto pose = some_pose(model);
  std::array<double, kNumJoints> measured_q{};
  for (size_t j = 0; j < measured_q.size(); ++j) measured_q[j] = pose[j];
  UpperBodyCommand command;
  for (int i = 0; i < kNumArmTargets; ++i) command.q[i] = 0.2;
  KinematicsData data;
  for (auto _ : state) {
    set_gravity_feedforward(command, model, measured_q, data);
    benchmark::DoNotOptimize(command.tau.data());
  }
}
BENCHMARK(BM_SetGravityFeedforward);

}  // namespace

BENCHMARK_MAIN();
