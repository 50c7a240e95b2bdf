#pragma once
// The G1 kinematic model read from its URDF (urdfdom inside), and forward kinematics.
// Model/data split: RobotModel is immutable; KinematicsData is a preallocated workspace.

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace omnidp::robot {

/// One movable joint, in episode order (the URDF's document order of movable joints).
struct JointInfo {
  std::string name;
  double lower = 0;     // [rad]
  double upper = 0;     // [rad]
  double effort = 0;    // [N·m]
  double velocity = 0;  // [rad/s]
};

/// One link of the kinematic tree, parents before children.
struct LinkInfo {
  std::string name;
  int parent = -1;  // index into links(); -1 for the root (pelvis)
  Eigen::Isometry3d parent_T_joint = Eigen::Isometry3d::Identity();  // joint origin in parent
  int joint = -1;  // episode index of the joint moving this link; -1 fixed
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // joint axis in the joint frame
  double mass_kg = 0;                               // the URDF's <inertial> mass; 0 without one
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    // centre of mass in the link frame [m]
};

class RobotModel {
 public:
  /// The G1 model shipped inside omnidp (robot/urdf/g1_29dof_dex3.urdf).
  static const RobotModel& g1();
  /// The text of that URDF (the simulator compiles it).
  static const char* g1_urdf_text();
  /// Parses a URDF file. Throws std::runtime_error naming the file and the problem.
  static RobotModel load(const std::filesystem::path& urdf);
  /// Parses URDF text; `source` names it in errors.
  static RobotModel parse(const std::string& xml, const std::string& source);

  const std::string& name() const { return name_; }
  const std::vector<JointInfo>& joints() const { return joints_; }
  /// Names of joints(), in episode order.
  std::vector<std::string> joint_names() const;
  const std::vector<LinkInfo>& links() const { return links_; }
  /// Index of a movable joint in episode order, or -1.
  int joint_index(std::string_view joint_name) const;
  /// Index of a link in links(), or -1.
  int link_index(std::string_view link_name) const;
  /// Throws std::out_of_range naming the link when it does not exist.
  int require_link(std::string_view link_name) const;

 private:
  std::string name_;
  std::vector<JointInfo> joints_;
  std::vector<LinkInfo> links_;
};

/// Workspace of forward_kinematics: pose of every link in the root (pelvis) frame.
struct KinematicsData {
  std::vector<Eigen::Isometry3d> root_T_link;
  // gravity_torques' workspace, per link: the mass of the subtree it carries [kg] and that
  // subtree's mass-weighted centre [kg·m, root frame]. Sized on first use, reused after.
  std::vector<double> subtree_mass_kg;
  std::vector<Eigen::Vector3d> subtree_moment;
};

/// Poses of all links for joint positions `q` (episode order, joints().size() values).
void forward_kinematics(const RobotModel& model, std::span<const double> q, KinematicsData& data);

/// The joint torques that hold the robot still against gravity at `q` (episode order, [N·m]):
/// for each joint, minus the moment about its axis of the weight of every link it carries,
/// the root (pelvis) upright and fixed (gravity −9.81 m/s² along the root's z). What
/// xr_teleoperate sends as the arms' feed-forward torque (Pinocchio's RNEA at zero velocity and
/// acceleration). Fills `data` by forward_kinematics; writes `tau` (joints().size() values)
/// and allocates nothing once `data` has been used with this model.
void gravity_torques(const RobotModel& model, std::span<const double> q, KinematicsData& data,
                     std::span<double> tau);
/// The same, returned.
std::vector<double> gravity_torques(const RobotModel& model, std::span<const double> q,
                                    KinematicsData& data);

/// Pose of `link` relative to `base` for `q` (e.g. wrist in torso_link).
Eigen::Isometry3d relative_pose(const RobotModel& model, const KinematicsData& data, int base,
                                int link);

}  // namespace omnidp::robot
