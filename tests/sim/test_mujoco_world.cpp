#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "omnidp/sim/mujoco_world.hpp"

using namespace omnidp::sim;

namespace {
struct Hits {
  int on_top = 0, inside = 0, total = 0;
};
// Casts one frame (20k rays) and classifies the points in world coordinates against the table
// (top at 0.75 m, x 0.35..1.05, y −0.6..0.6).
Hits table_hits(const World& w, uint64_t first, std::vector<float>* out = nullptr) {
  LidarModel lidar;
  std::mt19937_64 rng(first + 1);
  std::vector<float> xyz;
  w.cast_rays(lidar, first, 20000, rng, xyz);
  const Eigen::Isometry3d pose = w.lidar_pose(lidar);
  const double top = w.geom_top_z("table_top");
  Hits h;
  for (size_t i = 0; i < xyz.size() / 3; ++i) {
    const Eigen::Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (p.norm() == 0) continue;
    ++h.total;
    const Eigen::Vector3d wp = pose * p;
    const bool over_interior = wp.x() > 0.40 && wp.x() < 1.00 && std::abs(wp.y()) < 0.55;
    if (!over_interior) continue;
    if (std::abs(wp.z() - top) < 0.08) ++h.on_top;
    if (wp.z() < top - 0.10 && wp.z() > 0.05) ++h.inside;  // below the top, above the floor
  }
  if (out) *out = xyz;
  return h;
}
}  // namespace

TEST(MujocoWorld, LoadsTheG1AndHoldsUncommandedJoints) {
  World w;
  EXPECT_EQ(w.model().joints().size(), 43u);
  for (int k = 0; k < 500; ++k) w.step();
  EXPECT_NEAR(w.time_s(), 1.0, 1e-9);
  for (double q : w.q()) ASSERT_LT(std::abs(q), 0.02);
  std::array<double, 4> quat;
  std::array<double, 3> gyro, acc;
  w.imu(quat, gyro, acc);
  EXPECT_NEAR(acc[2], 9.81, 0.05);  // upright torso at rest
}

TEST(MujocoWorld, ACommandedJointConverges) {
  World w;
  const int elbow = w.model().joint_index("left_elbow_joint");
  // Forearm up (flexing down would put the fingers on the table, which stops them).
  w.set_target(elbow, {-0.4, 0.0, 0.0, 80.0, 3.0, true});  // the arm gains of Unitree's teleop
  for (int k = 0; k < 1000; ++k) w.step();
  EXPECT_NEAR(w.q()[elbow], -0.4, 0.05);  // PD without gravity feed-forward sags a little
  EXPECT_NEAR(w.dq()[elbow], 0.0, 0.05);
  // Torque limits hold: a huge gain cannot exceed the effort limit.
  w.set_target(elbow, {2.0, 0.0, 0.0, 1e6, 0.0, true});
  w.step();
  EXPECT_LE(std::abs(w.tau()[elbow]), w.model().joints()[elbow].effort + 1e-9);
}

TEST(MujocoWorld, LidarPointsLandOnTheTableTopWhereGeometrySays) {
  World w;
  const Hits h = table_hits(w, 0);
  EXPECT_GT(h.total, 10000);
  EXPECT_GT(h.on_top, 300);
  EXPECT_EQ(h.inside, 0) << "points inside the table: the pose or the ray casting is wrong";
}

TEST(MujocoWorld, EachRayNamesTheBodyItHit) {
  World w;
  LidarModel lidar;
  lidar.range_noise_m = 0;  // points exactly where the rays hit
  std::mt19937_64 rng(3);
  std::vector<float> xyz;
  std::vector<int> hit_body;
  w.cast_rays(lidar, 0, 20000, rng, xyz, &hit_body);
  ASSERT_EQ(hit_body.size(), 20000u);
  const Eigen::Isometry3d pose = w.lidar_pose(lidar);
  // The default scene (sim/scenes/table.xml): the table's box 0.35..1.05 m ahead, y −0.6..0.6,
  // top at 0.75 m; a 10 cm box standing on it (box_red).
  const int table = w.body_id("table"), box = w.body_id("box_red");
  Eigen::Vector3d box_center = Eigen::Vector3d::Constant(NAN);
  for (const auto& b : w.free_bodies())
    if (b.name == "box_red") box_center << b.pos[0], b.pos[1], b.pos[2];
  int on_table = 0, on_box = 0;
  for (size_t i = 0; i < hit_body.size(); ++i) {
    const Eigen::Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    EXPECT_EQ(p.norm() == 0, hit_body[i] < 0) << "ray " << i;
    const Eigen::Vector3d wp = pose * p;
    if (hit_body[i] == table) {
      ++on_table;
      EXPECT_TRUE(wp.x() > 0.349 && wp.x() < 1.051 && std::abs(wp.y()) < 0.601 && wp.z() < 0.751)
          << "ray " << i << " named the table at " << wp.transpose();
    }
    if (hit_body[i] == box) {
      ++on_box;
      EXPECT_LT((wp - box_center).norm(), 0.05 * std::sqrt(3.0) + 0.001) << "ray " << i;
    }
  }
  EXPECT_GT(on_table, 300);
  EXPECT_GT(on_box, 5);
  EXPECT_THROW(w.body_id("no_such_body"), std::out_of_range);
}

TEST(MujocoWorld, FramesSampleNewDirectionsOfTheSameScene) {
  World w;
  std::vector<float> a, b;
  const Hits ha = table_hits(w, 0, &a);
  const Hits hb = table_hits(w, 20000, &b);
  std::set<std::tuple<float, float, float>> first;
  for (size_t i = 0; i < a.size() / 3; ++i)
    if (a[3 * i] != 0) first.insert({a[3 * i], a[3 * i + 1], a[3 * i + 2]});
  int same = 0;
  for (size_t i = 0; i < b.size() / 3; ++i)
    same += first.count({b[3 * i], b[3 * i + 1], b[3 * i + 2]}) > 0;
  EXPECT_EQ(same, 0);
  EXPECT_NEAR(static_cast<double>(hb.on_top), ha.on_top, 0.25 * ha.on_top);
  EXPECT_NEAR(static_cast<double>(hb.total), ha.total, 0.05 * ha.total);
  // The pattern never repeats: directions of ray i and i + 20000 differ.
  LidarModel lidar;
  EXPECT_GT((lidar_direction(lidar, 5) - lidar_direction(lidar, 20005)).norm(), 1e-3);
}

TEST(MujocoWorld, BadSceneFilesAreClearErrors) {
  WorldOptions o;
  o.scene_file = "/nonexistent/scene.xml";
  try {
    World w(o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.xml: cannot open scene file"),
              std::string::npos);
  }
}

TEST(MujocoWorld, TheLidarSeesTheRobotsOwnHandWhenTheArmIsRaised) {
  // At q = 0 the hands sit about 55° below the head, just outside the inverted MID-360's band
  // (−7..52°); raise the left arm forward and they come into view.
  World w;
  const auto& model = w.model();
  const int shoulder = model.joint_index("left_shoulder_pitch_joint");
  w.set_target(shoulder, {-0.9, 0, 0, 80, 3, true});
  for (int k = 0; k < 1000; ++k) w.step();
  ASSERT_NEAR(w.q()[shoulder], -0.9, 0.1);  // PD without gravity feed-forward sags
  const auto q = w.q();
  omnidp::robot::KinematicsData kin;
  omnidp::robot::forward_kinematics(model, q, kin);
  Eigen::Isometry3d world_T_pelvis = Eigen::Isometry3d::Identity();
  world_T_pelvis.translation() << 0, 0, 0.793;
  const Eigen::Vector3d hand = world_T_pelvis *
                               kin.root_T_link[model.require_link("left_wrist_yaw_link")] *
                               Eigen::Vector3d(0.06, 0, 0);
  LidarModel lidar;
  lidar.range_noise_m = 0;
  std::mt19937_64 rng(1);
  std::vector<float> xyz;
  w.cast_rays(lidar, 0, 20000, rng, xyz);
  const Eigen::Isometry3d pose = w.lidar_pose(lidar);
  int near = 0;
  for (size_t i = 0; i < xyz.size() / 3; ++i) {
    const Eigen::Vector3d p(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (p.norm() > 0 && ((pose * p) - hand).norm() < 0.045) ++near;
  }
  EXPECT_GT(near, 5) << "no LiDAR point on the raised hand at " << hand.transpose();
}

// The robot's contacts with the fixed scene, by part: nothing touches at the start (the feet
// on the floor are not counted); walked into a bench at knee height the legs push on it, the
// arms do not; side-stepped towards a post, the hanging arm touches it before any leg.
TEST(MujocoWorld, SceneContactSaysWhichPartOfTheRobotPushesOnTheFixedScene) {
  WorldOptions o;
  o.scene_xml =
      "<scene>\n"
      "  <geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>\n"
      "  <body name=\"bench\" pos=\"0.45 0 0.15\"><geom type=\"box\" size=\"0.05 0.4 "
      "0.15\"/></body>\n"
      "</scene>";
  World w(o);
  for (int k = 0; k < 100; ++k) w.step();
  const auto still = w.scene_contact();
  EXPECT_EQ(still.trunk_legs_n, 0);
  EXPECT_EQ(still.arms_hands_n, 0);
  EXPECT_TRUE(still.trunk_legs_hardest.empty());
  // Forward at 0.4 m/s for 1.5 s: the shins reach the bench's face (0.40 m ahead) on the way.
  double legs_max = 0, arms_max = 0;
  std::set<std::string> touched_bodies, touched_geoms;
  for (int k = 0; k < 750; ++k) {
    w.step({0.4, 0, 0});
    const auto c = w.scene_contact();
    legs_max = std::max(legs_max, c.trunk_legs_n);
    arms_max = std::max(arms_max, c.arms_hands_n);
    EXPECT_EQ(c.trunk_legs_hardest.empty(), c.trunk_legs_n == 0) << "at step " << k;
    if (!c.trunk_legs_hardest.empty()) {
      touched_bodies.insert(c.trunk_legs_hardest.robot_body);
      touched_geoms.insert(c.trunk_legs_hardest.scene_geom);
    }
  }
  std::string bodies;
  for (const auto& b : touched_bodies) bodies += " " + b;
  std::printf("walked into the bench: legs up to %.0f N, arms %.0f N; hardest on it:%s\n", legs_max,
              arms_max, bodies.c_str());
  EXPECT_GT(legs_max, 10) << "the legs were driven into the bench";
  EXPECT_EQ(arms_max, 0);
  // The bench's geom has no name: it is named by its body. Only legs (the shins' height).
  ASSERT_EQ(touched_geoms.size(), 1u);
  EXPECT_TRUE(touched_geoms.begin()->starts_with("geom ") &&
              touched_geoms.begin()->ends_with(" of bench"))
      << *touched_geoms.begin();
  for (const auto& b : touched_bodies)
    EXPECT_TRUE(b.find("knee") != std::string::npos || b.find("ankle") != std::string::npos ||
                b.find("hip") != std::string::npos)
        << b << " is not a leg link";
  // A world with the post only: side-step to the right until something touches it.
  o.scene_xml =
      "<scene>\n"
      "  <geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>\n"
      "  <geom name=\"post\" type=\"box\" pos=\"0 -0.55 0.75\" size=\"0.3 0.05 0.45\"/>\n"
      "</scene>";
  World side(o);
  World::SceneContact first;
  for (int k = 0; k < 1500 && first.arms_hands_n == 0 && first.trunk_legs_n == 0; ++k) {
    side.step({0, -0.3, 0});
    first = side.scene_contact();
  }
  std::printf("side-stepped to the post: arms %.1f N, trunk and legs %.1f N at the first touch\n",
              first.arms_hands_n, first.trunk_legs_n);
  EXPECT_GT(first.arms_hands_n, 0) << "no arm touched the post";
  EXPECT_EQ(first.trunk_legs_n, 0) << "a leg or the trunk touched the post before any arm";
}
