#include "omnidp/robot/robot_model.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace omnidp::robot {

namespace detail {
extern const char* const kG1Urdf;  // generated from robot/urdf/g1_29dof_dex3.urdf
}

namespace {

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// urdfdom keeps joints in a map; the episode order is the document order of movable joints.
std::vector<std::string> movable_joint_order(const std::string& xml) {
  std::vector<std::string> names;
  static const std::regex joint_tag(R"(<joint\b[^>]*>)");
  static const std::regex name_attr(R"re(\bname\s*=\s*"([^"]*)")re");
  static const std::regex type_attr(R"re(\btype\s*=\s*"([^"]*)")re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), joint_tag);
       it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    std::smatch n, t;
    if (!std::regex_search(tag, n, name_attr) || !std::regex_search(tag, t, type_attr)) continue;
    if (t[1] == "revolute" || t[1] == "continuous" || t[1] == "prismatic") names.push_back(n[1]);
  }
  return names;
}

}  // namespace

RobotModel RobotModel::parse(const std::string& xml, const std::string& source) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) throw std::runtime_error(source + ": not a valid URDF (urdfdom could not parse it)");
  RobotModel m;
  m.name_ = urdf->getName();
  std::map<std::string, int> joint_of;
  for (const std::string& name : movable_joint_order(xml)) {
    const auto j = urdf->getJoint(name);
    if (!j) throw std::runtime_error(source + ": joint " + name + " not found by urdfdom");
    if (j->type == urdf::Joint::PRISMATIC)
      throw std::runtime_error(source + ": joint " + name + " is prismatic, not supported");
    JointInfo info;
    info.name = name;
    if (j->limits) {
      info.lower = j->limits->lower;
      info.upper = j->limits->upper;
      info.effort = j->limits->effort;
      info.velocity = j->limits->velocity;
    }
    if (j->type == urdf::Joint::REVOLUTE && !(info.lower < info.upper))
      throw std::runtime_error(source + ": joint " + name + " has no valid <limit>");
    joint_of[name] = static_cast<int>(m.joints_.size());
    m.joints_.push_back(info);
  }
  // Links parents-first, walking down from the root.
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{urdf->getRoot(), -1}};
  while (!stack.empty()) {
    auto [link, parent] = stack.back();
    stack.pop_back();
    LinkInfo info;
    info.name = link->name;
    info.parent = parent;
    if (const auto& j = link->parent_joint) {
      info.parent_T_joint = to_eigen(j->parent_to_joint_origin_transform);
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
        info.joint = joint_of.at(j->name);
        info.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
      }
    }
    if (link->inertial) {
      info.mass_kg = link->inertial->mass;
      const auto& o = link->inertial->origin.position;
      info.com = Eigen::Vector3d(o.x, o.y, o.z);
      if (!(info.mass_kg >= 0) || !info.com.allFinite())
        throw std::runtime_error(source + ": link " + link->name + " has an invalid <inertial>");
    }
    const int index = static_cast<int>(m.links_.size());
    m.links_.push_back(info);
    for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it)
      stack.emplace_back(*it, index);
  }
  return m;
}

RobotModel RobotModel::load(const std::filesystem::path& urdf) {
  std::ifstream in(urdf);
  if (!in) throw std::runtime_error(urdf.string() + ": cannot open URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), urdf.string());
}

const RobotModel& RobotModel::g1() {
  static const RobotModel model = parse(detail::kG1Urdf, "built-in g1_29dof_dex3.urdf");
  return model;
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> names;
  for (const auto& j : joints_) names.push_back(j.name);
  return names;
}

const char* RobotModel::g1_urdf_text() { return detail::kG1Urdf; }

int RobotModel::joint_index(std::string_view n) const {
  for (size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == n) return static_cast<int>(i);
  return -1;
}

int RobotModel::link_index(std::string_view n) const {
  for (size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == n) return static_cast<int>(i);
  return -1;
}

int RobotModel::require_link(std::string_view n) const {
  const int i = link_index(n);
  if (i < 0) throw std::out_of_range(name_ + ": no link named " + std::string(n));
  return i;
}

void forward_kinematics(const RobotModel& model, std::span<const double> q, KinematicsData& data) {
  const auto& links = model.links();
  if (q.size() != model.joints().size())
    throw std::invalid_argument("forward_kinematics: q has " + std::to_string(q.size()) +
                                " values, the model has " + std::to_string(model.joints().size()) +
                                " joints");
  data.root_T_link.resize(links.size());
  for (size_t i = 0; i < links.size(); ++i) {
    const LinkInfo& l = links[i];
    Eigen::Isometry3d t = l.parent < 0 ? Eigen::Isometry3d::Identity()
                                       : data.root_T_link[l.parent] * l.parent_T_joint;
    if (l.joint >= 0) t.rotate(Eigen::AngleAxisd(q[l.joint], l.axis));
    data.root_T_link[i] = t;
  }
}

void gravity_torques(const RobotModel& model, std::span<const double> q, KinematicsData& data,
                     std::span<double> tau) {
  if (tau.size() != model.joints().size())
    throw std::invalid_argument("gravity_torques: tau has " + std::to_string(tau.size()) +
                                " values, the model has " + std::to_string(model.joints().size()) +
                                " joints");
  forward_kinematics(model, q, data);
  const auto& links = model.links();
  const Eigen::Vector3d g(0, 0, -9.81);
  // Each link's subtree: its mass and mass-weighted centre (children after parents, so a
  // backwards pass adds every child into its parent).
  auto& mass = data.subtree_mass_kg;
  auto& moment = data.subtree_moment;
  mass.assign(links.size(), 0.0);
  moment.assign(links.size(), Eigen::Vector3d::Zero());
  for (size_t i = links.size(); i-- > 0;) {
    mass[i] += links[i].mass_kg;
    moment[i] += links[i].mass_kg * (data.root_T_link[i] * links[i].com);
    if (links[i].parent >= 0) {
      mass[static_cast<size_t>(links[i].parent)] += mass[i];
      moment[static_cast<size_t>(links[i].parent)] += moment[i];
    }
  }
  std::fill(tau.begin(), tau.end(), 0.0);
  for (size_t i = 0; i < links.size(); ++i) {
    if (links[i].joint < 0) continue;
    const Eigen::Vector3d p = data.root_T_link[i].translation();
    const Eigen::Vector3d axis = data.root_T_link[i].linear() * links[i].axis;
    // Gravity's moment about the joint: (centre − p) × (m g) = moment × g − m p × g.
    const Eigen::Vector3d torque = moment[i].cross(g) - mass[i] * p.cross(g);
    tau[static_cast<size_t>(links[i].joint)] = -axis.dot(torque);
  }
}

std::vector<double> gravity_torques(const RobotModel& model, std::span<const double> q,
                                    KinematicsData& data) {
  std::vector<double> tau(model.joints().size());
  gravity_torques(model, q, data, tau);
  return tau;
}

Eigen::Isometry3d relative_pose(const RobotModel&, const KinematicsData& data, int base, int link) {
  return data.root_T_link.at(base).inverse() * data.root_T_link.at(link);
}

}  // namespace omnidp::robot
