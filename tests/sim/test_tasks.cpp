// The simulated tasks (sim/tasks): seeded layouts, their scenes in MuJoCo, and the success
// predicates on hand-placed states — judged both on poses given directly and on the simulator's
// own bodies after physics settled them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "omnidp/sim/mujoco_world.hpp"
#include "omnidp/sim/tasks/evaluation.hpp"
#include "omnidp/sim/tasks/task.hpp"

namespace omnidp::sim::tasks {
namespace {

std::vector<BodyPose> initial_poses(const TaskLayout& l) {
  std::vector<BodyPose> out;
  for (const auto& o : l.objects)
    out.push_back({o.name, o.pos, {std::cos(o.yaw / 2), 0, 0, std::sin(o.yaw / 2)}});
  return out;
}

BodyPose& pose(std::vector<BodyPose>& poses, const std::string& name) {
  for (auto& p : poses)
    if (p.name == name) return p;
  throw std::out_of_range(name);
}

std::vector<BodyPose> from_world(const World& w) {
  std::vector<BodyPose> out;
  for (const auto& b : w.free_bodies()) out.push_back({b.name, b.pos, b.quat});
  return out;
}

TEST(TaskLayouts, SameSeedSameLayoutOtherSeedsDiffer) {
  for (const auto kind : {TaskKind::kPickPlace, TaskKind::kPourOv}) {
    EXPECT_EQ(scene_mjcf(make_layout(kind, 7)), scene_mjcf(make_layout(kind, 7)));
    std::set<std::string> scenes;
    for (uint64_t seed = 0; seed < 20; ++seed) scenes.insert(scene_mjcf(make_layout(kind, seed)));
    EXPECT_EQ(scenes.size(), 20u) << to_text(kind);
  }
  EXPECT_EQ(parse_task("pour-ov"), TaskKind::kPourOv);
  EXPECT_THROW(parse_task("stack"), std::invalid_argument);
}

TEST(TaskLayouts, PickPlaceStartsApartOnTheTableWithinReach) {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const auto l = make_layout(TaskKind::kPickPlace, seed);
    const auto& box = l.objects.at(0);
    ASSERT_EQ(box.name, "box");
    EXPECT_NEAR(box.pos[2] - box.size[2], l.table_top_z, 1e-12);
    EXPECT_GE(std::hypot(box.pos[0] - l.zone_center[0], box.pos[1] - l.zone_center[1]), 0.13);
    // Within the hand's reach (docs/sim.md): 0.28-0.34 m ahead, on the table.
    EXPECT_GE(box.pos[0], 0.28);
    EXPECT_LE(box.pos[0], 0.34);
    EXPECT_GT(box.pos[0] - box.size[0] * std::sqrt(2.0), l.table_front_x);
    EXPECT_FALSE(evaluate(l, initial_poses(l)).success) << "seed " << seed;
    EXPECT_GE(l.objects.size(), 2u);  // a distractor or two
  }
}

TEST(TaskLayouts, PourOvCupIsOutsideAForwardCameraView) {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const auto l = make_layout(TaskKind::kPourOv, seed);
    const auto& cup = l.objects.at(0);
    ASSERT_EQ(cup.name, "cup");
    const double from_forward = std::atan2(std::abs(cup.pos[1]), cup.pos[0]);
    EXPECT_GT(from_forward, 60 * M_PI / 180) << "seed " << seed;
    EXPECT_EQ(l.balls, 4);
    EXPECT_FALSE(evaluate(l, initial_poses(l)).success);
  }
}

// What the task's name asks: a forward camera cannot see the cup (above), the head MID-360 can,
// from the robot's first frame on: clear of the shoulder's shadow (a cup less than ~8 cm ahead of
// the pelvis is hidden behind it: 0-3 rays of 20 000), within the 1.3 m crop.
TEST(TaskScenes, PourOvCupIsInTheLidarsViewFromTheStart) {
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const auto l = make_layout(TaskKind::kPourOv, seed);
    WorldOptions o;
    o.scene_xml = scene_mjcf(l);
    World w(o);
    for (int i = 0; i < 50; ++i) w.step();
    const LidarModel lidar;
    std::mt19937_64 rng(seed);
    std::vector<float> xyz;
    std::vector<int> hit_body;
    w.cast_rays(lidar, 0, lidar.points_per_second / 10, rng, xyz, &hit_body);  // one 10 Hz frame
    const int cup = w.body_id("cup");
    int on_cup = 0;
    for (size_t k = 0; k < hit_body.size(); ++k)
      if (hit_body[k] == cup && std::hypot(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]) <= 1.3)
        ++on_cup;
    EXPECT_GE(on_cup, 10) << "seed " << seed << ": cup at " << l.objects.at(0).pos[0] << ", "
                          << l.objects.at(0).pos[1];
  }
}

TEST(TaskPredicates, PickPlaceOnHandPlacedPoses) {
  const auto l = make_layout(TaskKind::kPickPlace, 3);
  const auto& box = l.objects.at(0);
  auto poses = initial_poses(l);
  auto& p = pose(poses, "box");
  p.pos = {l.zone_center[0] + 0.03, l.zone_center[1] - 0.03, l.table_top_z + box.size[2]};
  p.quat = {1, 0, 0, 0};
  auto v = evaluate(l, poses);
  EXPECT_TRUE(v.success) << v.summary;
  EXPECT_NEAR(v.box_from_zone[0], 0.03, 1e-12);
  p.pos[0] = l.zone_center[0] + l.zone_half_size + 0.01;  // just beside the zone
  EXPECT_FALSE(evaluate(l, poses).success);
  p.pos = {l.zone_center[0], l.zone_center[1], l.table_top_z + box.size[2] + 0.10};  // held above
  v = evaluate(l, poses);
  EXPECT_FALSE(v.success);
  EXPECT_NEAR(v.box_bottom_above_table, 0.10, 1e-9);
  // On its side (turned 90° about x): the lowest corner is judged, not the centre.
  p.pos = {l.zone_center[0], l.zone_center[1], l.table_top_z + box.size[1]};
  p.quat = {std::sqrt(0.5), std::sqrt(0.5), 0, 0};
  EXPECT_TRUE(evaluate(l, poses).success) << evaluate(l, poses).summary;
  poses.erase(poses.begin());
  EXPECT_THROW(evaluate(l, poses), std::invalid_argument);
}

TEST(TaskPredicates, PourOvCountsBallsInTheBowl) {
  const auto l = make_layout(TaskKind::kPourOv, 5);
  auto poses = initial_poses(l);
  const auto& c = l.bowl_center;
  for (int i = 0; i < 3; ++i)
    pose(poses, "ball_" + std::to_string(i)).pos = {c[0] + 0.02 * (i - 1), c[1], c[2] + 0.01};
  auto v = evaluate(l, poses);
  EXPECT_TRUE(v.success) << v.summary;
  EXPECT_EQ(v.balls_in_bowl, 3);
  pose(poses, "ball_2").pos = {c[0] + l.bowl_inner_radius + 0.01, c[1], c[2] + 0.01};  // beside
  v = evaluate(l, poses);
  EXPECT_FALSE(v.success);
  EXPECT_EQ(v.balls_in_bowl, 2);
  pose(poses, "ball_2").pos = {c[0], c[1], c[2] + l.bowl_height + 0.05};  // above the rim
  EXPECT_EQ(evaluate(l, poses).balls_in_bowl, 2);
}

// The scenes in MuJoCo: they compile, the objects stay where they were put, and the predicate
// on the simulator's own bodies agrees with the hand-placed state.
TEST(TaskScenes, PickPlaceSettlesAndJudgesTheSimulatorsBox) {
  const auto l = make_layout(TaskKind::kPickPlace, 11);
  WorldOptions o;
  o.scene_xml = scene_mjcf(l);
  World w(o);
  EXPECT_NEAR(w.geom_top_z("table_top"), l.table_top_z, 1e-9);
  for (int i = 0; i < 500; ++i) w.step();  // 1 s
  auto v = evaluate(l, from_world(w));
  EXPECT_FALSE(v.success) << v.summary;
  EXPECT_NEAR(v.box_bottom_above_table, 0, 0.005) << "the box rests on the table";
  const auto& box = l.objects.at(0);
  w.place_free_body("box",
                    {l.zone_center[0], l.zone_center[1], l.table_top_z + box.size[2] + 0.03});
  for (int i = 0; i < 500; ++i) w.step();  // dropped 3 cm into the zone
  v = evaluate(l, from_world(w));
  EXPECT_TRUE(v.success) << v.summary;
  EXPECT_THROW(w.place_free_body("table", {0, 0, 0}), std::out_of_range);
}

TEST(TaskScenes, PourOvBallsStayInTheCupAndLandInTheBowl) {
  const auto l = make_layout(TaskKind::kPourOv, 2);
  WorldOptions o;
  o.scene_xml = scene_mjcf(l);
  World w(o);
  for (int i = 0; i < 500; ++i) w.step();
  const auto& cup = l.objects.at(0);
  for (const auto& b : w.free_bodies()) {
    if (b.name.rfind("ball_", 0) != 0) continue;
    EXPECT_LT(std::hypot(b.pos[0] - cup.pos[0], b.pos[1] - cup.pos[1]), cup.size[0]) << b.name;
    EXPECT_GT(b.pos[2], l.table_top_z) << b.name << " fell out of the cup";
  }
  EXPECT_FALSE(evaluate(l, from_world(w)).success);
  const auto& c = l.bowl_center;
  for (int i = 0; i < l.balls; ++i)  // poured by hand: dropped over the bowl
    w.place_free_body(
        "ball_" + std::to_string(i),
        {c[0] + 0.025 * std::cos(i * 1.57), c[1] + 0.025 * std::sin(i * 1.57), c[2] + 0.08});
  for (int i = 0; i < 1000; ++i) w.step();
  const auto v = evaluate(l, from_world(w));
  EXPECT_TRUE(v.success) << v.summary;
  EXPECT_EQ(v.balls_in_bowl, l.balls);
}

}  // namespace
}  // namespace omnidp::sim::tasks

// Wilson score intervals against published values (Newcombe 1998, table I; 95 %).
TEST(TaskEvaluation, WilsonIntervalMatchesPublishedValues) {
  using omnidp::sim::tasks::wilson_interval;
  const auto half = wilson_interval(5, 10);
  EXPECT_DOUBLE_EQ(half.rate, 0.5);
  EXPECT_NEAR(half.low, 0.2366, 1e-4);
  EXPECT_NEAR(half.high, 0.7634, 1e-4);
  const auto none = wilson_interval(0, 10);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775, 1e-4);
  const auto all = wilson_interval(10, 10);
  EXPECT_NEAR(all.low, 0.7225, 1e-4);
  EXPECT_EQ(all.high, 1.0);
  const auto some = wilson_interval(81, 263);  // Newcombe's example
  EXPECT_NEAR(some.low, 0.2553, 1e-4);
  EXPECT_NEAR(some.high, 0.3662, 1e-4);
  EXPECT_TRUE(std::isnan(wilson_interval(0, 0).rate));
  EXPECT_TRUE(std::isnan(wilson_interval(3, 2).low));
}

TEST(TaskEvaluation, TableCountsFinishedTrialsOnly) {
  using namespace omnidp::sim::tasks;
  std::vector<TrialResult> r(3);
  r[0].success = true;
  r[0].end = TrialEnd::kSuccess;
  r[1].end = TrialEnd::kTimeLimit;
  r[2].end = TrialEnd::kStopped;
  const auto c = count_trials(r);
  EXPECT_EQ(c.trials, 2);
  EXPECT_EQ(c.successes, 1);
  const std::string t = success_table("pick-place", "hold", r);
  EXPECT_NE(t.find("success: 1 / 2 = 50 %"), std::string::npos) << t;
  EXPECT_NE(t.find("stopped"), std::string::npos) << t;
  // The carried object's rise is shown where it was measured, and only there.
  EXPECT_EQ(t.find("rose at most"), std::string::npos) << t;
  r[0].object_rise_max_m = 0.0612;
  const std::string t2 = success_table("pick-place", "hold", r);
  EXPECT_NE(t2.find("rose at most 0.061 m"), std::string::npos) << t2;
  EXPECT_EQ(t2.find("walked"), std::string::npos) << t2;  // the base: likewise
  r[0].base_travel_max_m = 0.514;
  r[0].base_turn_max_rad = 1.25;
  r[0].base_height_min_m = 0.7204;
  const std::string t3 = success_table("pour-ov", "w.h5", r);
  EXPECT_NE(t3.find("walked 0.51 m, turned 1.25 rad, pelvis down to 0.720 m"), std::string::npos)
      << t3;
  r[0].base_turn_toward_object_max_rad = 0.0;  // turned the other way
  const std::string t4 = success_table("pour-ov", "w.h5", r);
  EXPECT_NE(t4.find("turned 1.25 rad (0.00 towards the cup), pelvis down to 0.720 m"),
            std::string::npos)
      << t4;
  // Contact with the fixed scene: said where it happened, and only there.
  EXPECT_EQ(t4.find("fixed scene"), std::string::npos) << t4;
  r[0].body_scene_force_max_n = 0;
  r[0].arms_scene_force_max_n = 0;
  EXPECT_EQ(success_table("pour-ov", "w.h5", r).find("fixed scene"), std::string::npos);
  r[0].body_scene_force_max_n = 812.4;
  r[0].body_scene_first_touch_s = 7.46;
  r[0].arms_scene_force_max_n = 31.2;
  const std::string t5 = success_table("pour-ov", "w.h5", r);
  EXPECT_NE(t5.find("; trunk or legs hit the fixed scene at 7.5 s, up to 812 N; arms or hands on "
                    "the fixed scene up to 31 N"),
            std::string::npos)
      << t5;
  r[0].body_scene_first_touch_robot_body = "left_knee_link";
  r[0].body_scene_first_touch_scene_geom = "table_top";
  r[0].body_scene_force_max_robot_body = "torso_link";
  r[0].body_scene_force_max_scene_geom = "cup_stand";
  const std::string t5b = success_table("pour-ov", "w.h5", r);
  EXPECT_NE(t5b.find("; trunk or legs hit the fixed scene at 7.5 s (left_knee_link on table_top), "
                     "up to 812 N (torso_link on cup_stand); arms"),
            std::string::npos)
      << t5b;
  EXPECT_EQ(t5.find("behind real time"), std::string::npos) << t5;
  r[0].sim_lag_given_up_s = 0.734;
  const std::string t6 = success_table("pour-ov", "w.h5", r);
  EXPECT_NE(t6.find("; the simulator fell 0.73 s behind real time"), std::string::npos) << t6;
  EXPECT_EQ(carried_object(TaskKind::kPickPlace), "box");
  EXPECT_EQ(carried_object(TaskKind::kPourOv), "cup");
}

TEST(TaskEvaluation, TurnTowardsTheObjectIsSignedByItsSide) {
  using namespace omnidp::sim::tasks;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const auto l = make_layout(TaskKind::kPourOv, seed);
    const double side = l.objects.at(0).pos[1] > 0 ? 1.0 : -1.0;  // the cup: left or right
    const std::array<double, 4> start{0, 0, 0.793, 0};
    EXPECT_NEAR(turn_toward_object(l, start, {0.1, 0, 0.72, side * 0.9}), 0.9, 1e-12);
    EXPECT_NEAR(turn_toward_object(l, start, {0, 0, 0.79, -side * 0.4}), -0.4, 1e-12);
    // Seen from a start facing away from the table, the cup is on the other side.
    const std::array<double, 4> back{0, 0, 0.793, 3.14159265358979323846};
    EXPECT_NEAR(turn_toward_object(l, back, {0, 0, 0.793, back[3] - side * 0.5}), 0.5, 1e-12);
  }
  TaskLayout none = make_layout(TaskKind::kPourOv, 1);
  none.objects.clear();
  EXPECT_TRUE(std::isnan(turn_toward_object(none, {0, 0, 0, 0}, {0, 0, 0, 1})));
}
