#pragma once
// The simulated G1 in its scene (MuJoCo inside): joint PD motors, kinematic base motion, and
// ray casting for the head MID-360.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "omnidp/robot/robot_model.hpp"

namespace omnidp::sim {

inline constexpr int kNumJoints = 43;

struct WorldOptions {
  std::filesystem::path scene_file;  // MJCF <scene> fragment; empty: the built-in table scene
  std::string scene_xml;  // the fragment itself (a task's scene, sim/tasks); wins over scene_file
  double timestep_s = 0.002;       // physics step [s] (500 Hz, the rt/lowstate rate)
  double pelvis_height_m = 0.793;  // standing pelvis height [m]
  double hold_kp = 60.0;           // PD holding joints nobody commands [N·m/rad]
  double hold_kd = 2.0;            // [N·m·s/rad]
  // The kinematic base. true: the pelvis on four joints (x, y, z, yaw) that each step sets to
  // the base's pose and velocity, so contacts see the body move and friction carries what a
  // hand holds; their armature [kg, kg·m²] keeps the limbs' forces from moving it within a step
  // (1e4 let them; 1e7 made the solver jitter the scene). false: a mocap body, moved without
  // velocity (a held object slips out as the body moves; docs/sim.md "The base").
  bool base_on_joints = true;
  double base_armature = 1e5;
  void validate() const;
};

/// One joint's motor command, with the robot's semantics:
/// tau = tau_ff + kp·(q − q_measured) + kd·(dq − dq_measured), clipped to the joint's effort limit.
struct MotorTarget {
  double q = 0, dq = 0, tau = 0, kp = 0, kd = 0;
  bool active = false;  // false: the joint is held where it was when it became inactive
  double gravity_compensation =
      0;  // share of the gravity torque (qfrc_bias) added, 0..1
          // (the robot's own controller compensates; a user's PD does not)
};

/// The MID-360 pattern: 360° × (−7°..52°), non-repetitive (each frame samples new directions).
struct LidarModel {
  double elevation_min_deg = -7.0;
  double elevation_max_deg = 52.0;
  double max_range_m = 40.0;
  double range_noise_m = 0.02;  // 1 sigma
  int points_per_second = 200000;
  bool upside_down = true;  // mounted inverted on the G1 head (docs/lidar.md)
};

class World {
 public:
  /// Compiles the G1 URDF plus the scene. Throws std::runtime_error with MuJoCo's message.
  explicit World(const WorldOptions& options = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// One physics step: motors, then mj_step; the base moves by `base_velocity` (vx, vy, dyaw in
  /// the base frame [m/s, rad/s]) kinematically, and vertically to the set height (a change
  /// faster than 1 m/s is a placement, without velocity).
  void step(const std::array<double, 3>& base_velocity = {0, 0, 0});
  double time_s() const;
  /// Pelvis height above the floor from the next step on [m] (the locomotion controller's
  /// stand height); WorldOptions::pelvis_height_m at the start.
  void set_base_height(double z_m);
  /// Kinematic base pose in the world: x, y, z [m], yaw [rad].
  std::array<double, 4> base_pose() const;

  void set_target(int joint, const MotorTarget& target);
  const MotorTarget& target(int joint) const;

  std::array<double, kNumJoints> q() const;    // [rad], episode order
  std::array<double, kNumJoints> dq() const;   // [rad/s]
  std::array<double, kNumJoints> tau() const;  // applied motor torque [N·m]
  /// Torso IMU: orientation (w, x, y, z) in the world, angular velocity and specific force in
  /// the torso frame.
  void imu(std::array<double, 4>& quat, std::array<double, 3>& gyro,
           std::array<double, 3>& acc) const;
  /// Pelvis IMU, the same in the pelvis frame: what the G1's rt/lowstate carries (its torso IMU
  /// is rt/secondary_imu).
  void pelvis_imu(std::array<double, 4>& quat, std::array<double, 3>& gyro,
                  std::array<double, 3>& acc) const;

  /// Pose of the LiDAR's own frame in the world (mid360_link, turned π about x when upside down).
  Eigen::Isometry3d lidar_pose(const LidarModel& lidar) const;
  /// Casts `n` rays of the pattern, starting at pattern index `first_ray`; returns points in the
  /// LiDAR frame, x, y, z per ray [m] (zero for no return within range). With `hit_body`
  /// (resized to n), also the body each ray hit, in body_id's numbering: −1 exactly where the
  /// point is zero; 0 ("world") for the scene's geoms outside any body (floor, stands, walls).
  void cast_rays(const LidarModel& lidar, uint64_t first_ray, int n, std::mt19937_64& rng,
                 std::vector<float>& xyz, std::vector<int>* hit_body = nullptr) const;
  /// The body's number in cast_rays' `hit_body`. Throws std::out_of_range naming an unknown body.
  int body_id(const std::string& body) const;

  /// Every body with a free joint (the scene's movable objects): name, position [m] and
  /// orientation (w, x, y, z) in the world.
  struct FreeBody {
    std::string name;
    std::array<double, 3> pos{};
    std::array<double, 4> quat{1, 0, 0, 0};
  };
  std::vector<FreeBody> free_bodies() const;
  /// Places a free body (at rest). Throws std::out_of_range naming a body without a free joint.
  void place_free_body(const std::string& name, const std::array<double, 3>& pos,
                       const std::array<double, 4>& quat = {1, 0, 0, 0});

  /// Where one contact was: the robot's body (its URDF link) and the fixed scene's geom (its
  /// name in the scene; unnamed: "geom N of B", B its body or "the world"). Both empty: no
  /// contact.
  struct SceneTouch {
    std::string robot_body;
    std::string scene_geom;
    bool empty() const { return robot_body.empty(); }
  };
  /// The robot's contacts with the fixed scene after the latest step: every geom of a body
  /// welded to the world (the table, the cup's stand, the bowl, walls), but not a plane (the
  /// floor the feet stand on) and not the movable objects. Normal forces [N], summed over the
  /// contacts, by the part of the robot that touches. The base is kinematic: a body driven into
  /// the table is not stopped by it, and this is how much it pushes.
  struct SceneContact {
    double trunk_legs_n = 0;  // pelvis, waist, torso, legs: what walking carries into things
    double arms_hands_n = 0;  // shoulders to finger tips
    /// The trunk's or legs' contact with the greatest normal force in this step (empty: no
    /// force on any).
    SceneTouch trunk_legs_hardest;
  };
  SceneContact scene_contact() const;

  /// World height of a geom's top face (tests: where the table top is).
  double geom_top_z(const std::string& geom) const;
  const robot::RobotModel& model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Direction of ray `index` of the pattern in the sensor frame (unit vector).
Eigen::Vector3d lidar_direction(const LidarModel& lidar, uint64_t index);

}  // namespace omnidp::sim
