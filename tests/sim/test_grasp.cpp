#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/mujoco_world.hpp"
#include "omnidp/sim/tasks/task.hpp"

using namespace omnidp;

TEST(GraspProbe, Tree) {
  const auto& m = robot::RobotModel::g1();
  std::vector<double> q(m.joints().size(), 0.0);
  robot::KinematicsData kd;
  robot::forward_kinematics(m, q, kd);
  for (size_t i = 0; i < m.links().size(); ++i) {
    const auto& l = m.links()[i];
    if (l.name.find("right") == std::string::npos && l.name != "torso_link") continue;
    const auto& T = kd.root_T_link[i];
    std::printf(
        "%-34s parent %-28s joint %3d  pos %.3f %.3f %.3f  x-axis %.2f %.2f %.2f  axis %.0f %.0f "
        "%.0f\n",
        l.name.c_str(), l.parent >= 0 ? m.links()[l.parent].name.c_str() : "-", l.joint,
        T.translation().x(), T.translation().y(), T.translation().z(), T.linear()(0, 0),
        T.linear()(1, 0), T.linear()(2, 0), l.axis.x(), l.axis.y(), l.axis.z());
  }
  for (int j = 36; j < 43; ++j)
    std::printf("joint %d %s [%.2f, %.2f] effort %.1f\n", j, m.joints()[j].name.c_str(),
                m.joints()[j].lower, m.joints()[j].upper, m.joints()[j].effort);
}

#include "omnidp/teleop/arm_ik.hpp"

TEST(GraspProbe, Reach) {
  const auto& m = robot::RobotModel::g1();
  const auto chain = robot::ArmChain::make(m, robot::Arm::kRight);
  teleop::ArmIk ik(chain);
  Eigen::Isometry3d ee0;
  robot::arm_forward(chain, robot::ArmVector::Zero(), ee0);
  std::printf("zero-pose ee in torso: %.3f %.3f %.3f\n", ee0.translation().x(),
              ee0.translation().y(), ee0.translation().z());
  const double torso_z = 0.793 + 0.044;
  for (double y : {-0.30, -0.22, -0.14, -0.06, 0.02})
    for (double z = 0.84; z <= 0.89; z += 0.04) {
      std::printf("y %.2f z %.2f:", y, z);
      for (double x = 0.20; x <= 0.33; x += 0.02) {
        Eigen::Isometry3d t = ee0;
        t.translation() = Eigen::Vector3d(x + 0.004, y, z - torso_z);
        const auto r = ik.solve_from_anywhere(t, 16, 1);
        std::printf("  %.2f:%3.0fmm/%2.0fdeg", x, r.position_error_m * 1e3,
                    r.rotation_error_rad * 57.3);
      }
      std::printf("\n");
    }
}

#include <sstream>

#include "omnidp/teleop/hand_mapping.hpp"

namespace {
std::string probe_scene(double top_z, const Eigen::Vector3d& box, double h) {
  std::ostringstream s;
  s << "<scene><geom name=\"floor\" type=\"plane\" size=\"10 10 0.1\"/>"
    << "<body name=\"table\" pos=\"0.52 0 " << top_z / 2
    << "\"><geom name=\"table_top\" type=\"box\" size=\"0.30 0.6 " << top_z / 2 << "\"/></body>"
    << "<body name=\"box\" pos=\"" << box.x() << " " << box.y() << " " << box.z()
    << "\"><freejoint/>"
    << "<geom type=\"box\" size=\"" << h << " " << h << " " << h
    << "\" mass=\"0.1\" friction=\"1.2 0.01 0.001\"/></body></scene>";
  return s.str();
}
}  // namespace

TEST(GraspProbe, Lift) {
  const auto& m = robot::RobotModel::g1();
  const auto chain = robot::ArmChain::make(m, robot::Arm::kRight);
  teleop::ArmIk ik(chain);
  Eigen::Isometry3d ee0;
  robot::arm_forward(chain, robot::ArmVector::Zero(), ee0);
  const double pelvis = 0.74, torso_z = pelvis + 0.044;
  const double gx = std::getenv("GX") ? std::atof(std::getenv("GX")) : 0.06;
  const double gy = std::getenv("GY") ? std::atof(std::getenv("GY")) : 0.055;
  const double h = 0.025;
  // grasp: ee at (ex, ey, ez) world; box centre at ee + (gx, gy, 0)
  const Eigen::Vector3d ee_world(0.25, -0.16, torso_z + 0.03);
  const Eigen::Vector3d box = ee_world + Eigen::Vector3d(gx, gy, 0);
  const double top = box.z() - h;
  sim::WorldOptions wo;
  wo.scene_xml = probe_scene(top, box, h);
  sim::World w(wo);
  w.set_base_height(pelvis);
  auto solve = [&](const Eigen::Vector3d& p) {
    Eigen::Isometry3d t = ee0;
    t.translation() = p - Eigen::Vector3d(-0.004, 0, torso_z);
    auto r = ik.solve_from_anywhere(t, 16, 1);
    std::printf("ik %.3f %.3f %.3f: %.1f mm %.1f deg\n", p.x(), p.y(), p.z(),
                r.position_error_m * 1e3, r.rotation_error_rad * 57.3);
    return r.q;
  };
  const auto q_above = solve(ee_world + Eigen::Vector3d(0, 0, 0.07));
  const auto q_grasp = solve(ee_world);
  const auto q_lift = solve(ee_world + Eigen::Vector3d(0, 0, 0.08));
  teleop::HandMapping hm(m, robot::Hand::kRight);
  xr::XrController open_c, closed_c;
  closed_c.trigger = 1;
  closed_c.thumb = std::getenv("THUMB") != nullptr;
  const auto hand_open = hm.map(open_c), hand_closed = hm.map(closed_c);
  auto set_arm = [&](const robot::ArmVector& q) {
    for (int i = 0; i < 7; ++i) w.set_target(22 + i, {q[i], 0, 0, 80, 3, true, 1.0});
  };
  auto set_hand = [&](const teleop::HandTargets& q) {
    for (int i = 0; i < 7; ++i) w.set_target(36 + i, {q[i], 0, 0, 2, 0.1, true, 1.0});
  };
  auto box_pos = [&] {
    for (const auto& b : w.free_bodies())
      if (b.name == "box") return b.pos;
    return std::array<double, 3>{};
  };
  auto run = [&](double seconds, const robot::ArmVector& a, const robot::ArmVector& b,
                 const teleop::HandTargets& ha, const teleop::HandTargets& hb) {
    const int n = static_cast<int>(seconds / 0.002);
    for (int k = 0; k < n; ++k) {
      const double s = std::min(1.0, (k + 1.0) / (0.7 * n));
      set_arm(a + s * (b - a));
      teleop::HandTargets hq;
      for (int i = 0; i < 7; ++i) hq[i] = ha[i] + s * (hb[i] - ha[i]);
      set_hand(hq);
      w.step();
    }
    const auto p = box_pos();
    std::printf("t %.2f box %.3f %.3f %.3f\n", w.time_s(), p[0], p[1], p[2]);
  };
  const robot::ArmVector zero = robot::ArmVector::Zero();
  run(1.5, zero, q_above, hand_open, hand_open);
  run(1.5, q_above, q_grasp, hand_open, hand_open);
  run(1.0, q_grasp, q_grasp, hand_open, hand_closed);
  run(1.5, q_grasp, q_lift, hand_closed, hand_closed);
  run(1.0, q_lift, q_lift, hand_closed, hand_closed);
  std::printf("box start z %.3f end z %.3f\n", box.z(), box_pos()[2]);
}

TEST(GraspProbe, Seeds) {
  const auto& m = robot::RobotModel::g1();
  for (uint64_t seed = 0; seed < 12; ++seed) {
    const auto l = sim::tasks::make_layout(sim::tasks::TaskKind::kPickPlace, seed);
    const auto& b = l.objects[0];
    const bool right = b.pos[1] < 0;
    const auto chain = robot::ArmChain::make(m, right ? robot::Arm::kRight : robot::Arm::kLeft);
    teleop::ArmIk ik(chain);
    Eigen::Isometry3d ee0;
    robot::arm_forward(chain, robot::ArmVector::Zero(), ee0);
    const double torso_z = 0.74 + 0.044;
    const double inward = right ? 1 : -1;
    auto err = [&](double x, double y, double z) {
      Eigen::Isometry3d t = ee0;
      t.translation() = Eigen::Vector3d(x + 0.004, y, z - torso_z);
      const auto r = ik.solve_from_anywhere(t, 16, 1);
      return r.position_error_m * 1e3;
    };
    const double gx = b.pos[0] - 0.06, gy = b.pos[1] - inward * 0.045;
    const double px = l.zone_center[0] - 0.06, py = l.zone_center[1] - inward * 0.045;
    std::printf(
        "seed %2llu box %.3f %+.3f yaw %+.2f zone %.3f %+.3f | grasp %.0f above %.0f place %.0f up "
        "%.0f mm\n",
        (unsigned long long)seed, b.pos[0], b.pos[1], b.yaw, l.zone_center[0], l.zone_center[1],
        err(gx, gy, b.pos[2]), err(gx, gy, b.pos[2] + 0.065), err(px, py, b.pos[2]),
        err(px, py, b.pos[2] + 0.06));
  }
}
