#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "omnidp/robot/arm_kinematics.hpp"
#include "omnidp/view/view_messages.hpp"

using namespace omnidp;
using view::CloudKind;

namespace {
std::span<const uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}
}  // namespace

TEST(CloudMessage, RoundTripsToAMillimetreAndDropsNoReturns) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  std::vector<float> xyz;
  for (int i = 0; i < 1000; ++i) xyz.insert(xyz.end(), {u(rng), u(rng), u(rng)});
  xyz.insert(xyz.end(), {0, 0, 0, NAN, 1, 2, 1, INFINITY, 3});  // no return, two invalid
  std::string msg;
  view::encode_cloud(CloudKind::kFull, 123456789, xyz, 30000, NAN, msg);
  EXPECT_EQ(msg.size(), view::kCloudHeaderBytes + 1000 * 6);
  const auto m = view::decode_cloud(bytes(msg));
  EXPECT_EQ(m.kind, CloudKind::kFull);
  EXPECT_EQ(m.t_ns, 123456789);
  EXPECT_EQ(m.raw_points, 1003u);
  EXPECT_FLOAT_EQ(m.scale_m, 0.001f);
  EXPECT_TRUE(std::isnan(m.crop_radius_m));
  ASSERT_EQ(m.xyz.size(), 3000u);
  for (size_t i = 0; i < 3000; ++i)
    ASSERT_NEAR(m.xyz[i], xyz[i], 0.00051) << i;  // half a unit, and float rounding
}

TEST(CloudMessage, FarPointsGetACoarserScaleNotClipped) {
  const std::vector<float> xyz{70.f, -0.5f, 1.f, 0.3f, 0.2f, 0.1f};
  std::string msg;
  view::encode_cloud(CloudKind::kFull, 0, xyz, 100, NAN, msg);
  const auto m = view::decode_cloud(bytes(msg));
  EXPECT_FLOAT_EQ(m.scale_m, 0.003f);  // 70 m needs 3 mm per unit in int16
  EXPECT_NEAR(m.xyz[0], 70.f, 0.0015);
  EXPECT_NEAR(m.xyz[4], 0.2f, 0.0015);
}

TEST(CloudMessage, ALongScanIsThinnedEvenlyToTheLimit) {
  std::vector<float> xyz;
  for (int i = 0; i < 25000; ++i) xyz.insert(xyz.end(), {1.f + i * 1e-4f, 0.f, 0.f});
  std::string msg;
  view::encode_cloud(CloudKind::kCropped, 5, xyz, 10000, 1.3f, msg);
  const auto m = view::decode_cloud(bytes(msg));
  EXPECT_EQ(m.xyz.size() / 3, 8334u);  // every 3rd point of 25000
  EXPECT_LE(m.xyz.size() / 3, 10000u);
  EXPECT_FLOAT_EQ(m.crop_radius_m, 1.3f);
  EXPECT_NEAR(m.xyz[3], xyz[9], 0.0005);  // the 2nd kept point is the 4th of the scan
}

TEST(CloudMessage, DecodeNamesWhatIsWrong) {
  std::string msg;
  view::encode_cloud(CloudKind::kFull, 0, std::vector<float>{1, 2, 3}, 10, NAN, msg);
  auto expect_error = [](std::string m, const char* what) {
    try {
      view::decode_cloud(bytes(m));
      ADD_FAILURE() << "no error for " << what;
    } catch (const view::ViewError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error(msg.substr(0, 20), "shorter than the header");
  expect_error(msg.substr(0, msg.size() - 1), "1 points need 38 bytes");
  std::string bad = msg;
  bad[0] = 'X';
  expect_error(bad, "magic");
  bad = msg;
  bad[4] = 9;
  expect_error(bad, "version 9");
  bad = msg;
  bad[5] = 7;
  expect_error(bad, "unknown kind 7");
  EXPECT_THROW(view::encode_cloud(CloudKind::kFull, 0, std::vector<float>{1, 2}, 10, NAN, msg),
               view::ViewError);
  EXPECT_THROW(view::encode_cloud(CloudKind::kFull, 0, std::vector<float>{1, 2, 3}, 0, NAN, msg),
               view::ViewError);
}

namespace {
robot::RobotState standing() {
  robot::RobotState s;
  s.t_ns = 42;
  s.q.fill(0.0);
  s.imu_quat = {1, 0, 0, 0};
  return s;
}
}  // namespace

TEST(RobotView, StandingUprightTheLidarIsOverTheFeetAndLooksDownwardInverted) {
  const auto& model = robot::RobotModel::g1();
  const auto m = view::RobotViewModel::make(model);
  robot::KinematicsData fk;
  const auto v = view::robot_view(m, fk, standing(), {}, {}, {});
  // The simulator stands the pelvis at 0.793 m on these feet (sim/scenes/table.xml).
  EXPECT_NEAR(v.pelvis_height_m, 0.793, 0.01);
  // mid360_link: 0.416 m over torso_link, pitched 0.040 rad (the URDF), turned π about x.
  robot::forward_kinematics(model, standing().q, fk);
  const auto& root_T = fk.root_T_link;
  const Eigen::Vector3d lidar_in_pelvis = root_T[model.require_link("mid360_link")].translation();
  EXPECT_NEAR(v.floor_T_lidar.translation().z(), v.pelvis_height_m + lidar_in_pelvis.z(), 1e-9);
  const Eigen::Matrix3d R = v.floor_T_lidar.linear();
  EXPECT_NEAR(R(2, 2), -std::cos(0.0401), 1e-3);  // the sensor's z points down
  EXPECT_NEAR(R(0, 0), std::cos(0.0401), 1e-3);   // its x ahead
  EXPECT_NEAR(R(1, 1), -1.0, 1e-3);
  // The end-effector point is the IK's: arm_forward's ee in torso_link.
  const auto chain = robot::ArmChain::make(model, robot::Arm::kLeft);
  robot::ArmVector q = robot::ArmVector::Zero();
  Eigen::Isometry3d torso_T_ee;
  robot::arm_forward(chain, q, torso_T_ee);
  const Eigen::Vector3d ee = root_T[model.require_link("torso_link")] * torso_T_ee.translation();
  EXPECT_NEAR((v.arm[0][3] - (ee + Eigen::Vector3d(0, 0, v.pelvis_height_m))).norm(), 0, 1e-9);
  EXPECT_GT(v.arm[0][3].y(), 0.1);  // the left hand is on the left (+y)
  EXPECT_LT(v.arm[1][3].y(), -0.1);
}

TEST(RobotView, ATiltedPelvisTiltsTheViewButYawIsDropped) {
  const auto& model = robot::RobotModel::g1();
  const auto m = view::RobotViewModel::make(model);
  robot::KinematicsData fk;
  auto s = standing();
  const auto upright = view::robot_view(m, fk, s, {}, {}, {});
  // Yawed 90 degrees: the same view (F follows the heading).
  Eigen::Quaterniond yaw(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  s.imu_quat = {yaw.w(), yaw.x(), yaw.y(), yaw.z()};
  const auto yawed = view::robot_view(m, fk, s, {}, {}, {});
  EXPECT_TRUE(yawed.floor_T_lidar.isApprox(upright.floor_T_lidar, 1e-9));
  // Pitched forward 0.2 rad: the LiDAR (0.46 m over the pelvis) moves 0.09 m ahead and its x
  // axis points 0.2 rad further down.
  Eigen::Quaterniond pitch(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  s.imu_quat = {pitch.w(), pitch.x(), pitch.y(), pitch.z()};
  const auto pitched = view::robot_view(m, fk, s, {}, {}, {});
  EXPECT_GT(pitched.floor_T_lidar.translation().x(),
            upright.floor_T_lidar.translation().x() + 0.08);
  EXPECT_NEAR(std::asin(-pitched.floor_T_lidar.linear()(2, 0)) -
                  std::asin(-upright.floor_T_lidar.linear()(2, 0)),
              0.2, 1e-6);
}

TEST(RobotView, TargetsOnlyForEngagedArmsInTheFloorFrame) {
  const auto& model = robot::RobotModel::g1();
  const auto m = view::RobotViewModel::make(model);
  robot::KinematicsData fk;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() = Eigen::Vector3d(0.3, 0.2, 0.1);  // in torso_link
  const auto v =
      view::robot_view(m, fk, standing(), {target, target}, {true, false}, {true, false});
  ASSERT_TRUE(v.target[0]);
  EXPECT_FALSE(v.target[1]);
  robot::forward_kinematics(model, standing().q, fk);
  const Eigen::Vector3d expected =
      fk.root_T_link[model.require_link("torso_link")] * target.translation() +
      Eigen::Vector3d(0, 0, v.pelvis_height_m);
  EXPECT_NEAR((*v.target[0] - expected).norm(), 0, 1e-9);
  const auto j = nlohmann::json::parse(view::robot_message(v));
  EXPECT_EQ(j["type"], "robot");
  EXPECT_EQ(j["floor_T_lidar"].size(), 16u);
  EXPECT_DOUBLE_EQ(j["floor_T_lidar"][14].get<double>(), v.floor_T_lidar.translation().z());
  EXPECT_TRUE(j["targets"][1].is_null());
  EXPECT_EQ(j["engaged"][0], true);
  EXPECT_EQ(j["arms"][0].size(), 4u);
}

TEST(RobotView, AnUnheardHandLeavesTheArmsDrawn) {
  const auto& model = robot::RobotModel::g1();
  const auto m = view::RobotViewModel::make(model);
  robot::KinematicsData fk;
  auto s = standing();
  for (int i = 29; i < 36; ++i) s.q[i] = NAN;  // left hand not heard
  const auto v = view::robot_view(m, fk, s, {}, {}, {});
  for (const auto& p : v.arm[0]) EXPECT_TRUE(p.allFinite());
  EXPECT_TRUE(std::isfinite(v.pelvis_height_m));
}

TEST(Hud, NotMeasuredIsNull) {
  view::HudState h;
  h.recording = true;
  h.episode = 3;
  h.warnings = {"OTHER WRITER"};
  const auto j = nlohmann::json::parse(view::hud_message(h));
  EXPECT_EQ(j["type"], "hud");
  EXPECT_TRUE(j["lidar_hz"].is_null());
  EXPECT_TRUE(j["ik_ok_share"].is_null());
  EXPECT_TRUE(j["xr_to_wire_p50_ms"].is_null());
  EXPECT_EQ(j["episode"], 3);
  EXPECT_EQ(j["warnings"][0], "OTHER WRITER");
}
