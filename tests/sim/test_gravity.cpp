// robot::gravity_torques against MuJoCo's physics: sent as the feed-forward torque with a PD
// (xr_teleoperate's arm command), it holds the arms and the waist where they are sent; without
// it the same PD sags under the limbs' weight.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/mujoco_world.hpp"

using namespace omnidp;

namespace {

// Largest |q − q_target| over the waist and arm joints (12..28) after 3 s at kp 80, kd 3
// (measured: at most 0.004 rad with the feed-forward, 0.08-0.28 without — the waist pitch).
double hold_error(const std::vector<double>& target, bool feed_forward) {
  const auto& m = robot::RobotModel::g1();
  robot::KinematicsData kd;
  const auto tau = robot::gravity_torques(m, target, kd);
  sim::WorldOptions wo;  // nothing for the arms to touch
  wo.scene_xml = "<scene><geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\"/></scene>";
  sim::World w(wo);
  for (int j = 12; j <= 28; ++j)
    w.set_target(j, {target[j], 0, feed_forward ? tau[j] : 0.0, 80, 3, true, 0.0});
  for (int k = 0; k < 1500; ++k) w.step();
  const auto q = w.q();
  double worst = 0;
  for (int j = 12; j <= 28; ++j) worst = std::max(worst, std::abs(q[j] - target[j]));
  return worst;
}

}  // namespace

TEST(GravityTorques, HoldTheArmsAndWaistWhereTheyAreSent) {
  const auto& m = robot::RobotModel::g1();
  std::mt19937_64 rng(7);
  for (int pose = 0; pose < 4; ++pose) {
    std::vector<double> target(m.joints().size(), 0.0);
    // Arms raised forward and bent, the waist a little off straight (within the limits).
    for (int j = 15; j <= 28; ++j) {
      const auto& info = m.joints()[j];
      const double mid = 0.5 * (info.lower + info.upper), half = 0.25 * (info.upper - info.lower);
      target[j] = std::clamp(mid + std::uniform_real_distribution<double>(-half, half)(rng),
                             info.lower, info.upper);
    }
    target[15] = target[22] = -0.6;  // shoulders pitched forward: the arms' weight far out
    target[14] = 0.1;                // waist pitch
    const double with = hold_error(target, true), without = hold_error(target, false);
    EXPECT_LT(with, 0.01) << "pose " << pose;
    EXPECT_GT(without, 3 * with) << "pose " << pose;
  }
}
