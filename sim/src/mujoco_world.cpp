#include "omnidp/sim/mujoco_world.hpp"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace omnidp::sim {

namespace {

// The default scene, compiled in so `omnidp sim` runs from any directory.
const char* const kDefaultScene =
#include "table_scene.inc"
    ;

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Inner content of the scene's <scene> element.
std::string scene_body(const std::string& xml, const std::string& source) {
  const size_t open = xml.find("<scene");
  const size_t start = open == std::string::npos ? std::string::npos : xml.find('>', open);
  const size_t end = xml.rfind("</scene>");
  if (start == std::string::npos || end == std::string::npos || end < start)
    throw std::runtime_error(source + ": expected a <scene> ... </scene> element");
  return xml.substr(start + 1, end - start - 1);
}

mjModel* load_from_memory(const std::string& name, const std::string& text) {
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  if (mj_makeEmptyFileVFS(&vfs, name.c_str(), static_cast<int>(text.size())) != 0) {
    mj_deleteVFS(&vfs);
    throw std::runtime_error("MuJoCo: cannot create an in-memory file");
  }
  const int i = mj_findFileVFS(&vfs, name.c_str());
  std::memcpy(vfs.filedata[i], text.data(), text.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(name.c_str(), &vfs, error, sizeof error);
  mj_deleteVFS(&vfs);
  if (!m) throw std::runtime_error("MuJoCo: cannot compile " + name + ": " + error);
  return m;
}

// The URDF has no collision shapes: give each link a capsule from its origin to its child's
// joint (or a sphere at the end of a chain), group 1. The LiDAR sees them (the real sensor sees
// the robot's arms too). They collide with the scene but not with each other (contype 1 /
// conaffinity 2 against the scene's 1 / 1): the fingers rest on the table like the real hand.
double link_radius(const std::string& name) {
  if (name.find("palm") != std::string::npos) return 0.035;
  if (name.find("hand") != std::string::npos) return 0.011;
  // The wrist yaw link carries the fused Dex3-1 palm: capsules to the thumb's and the fingers'
  // bases, as thick as the palm (about 3 cm), so an object fits between palm and fingers.
  if (name.find("wrist_yaw") != std::string::npos) return 0.015;
  if (name.find("wrist") != std::string::npos) return 0.032;
  if (name.find("shoulder") != std::string::npos || name.find("elbow") != std::string::npos)
    return 0.038;
  if (name.find("hip") != std::string::npos || name.find("knee") != std::string::npos) return 0.05;
  if (name.find("ankle") != std::string::npos) return 0.035;
  if (name.find("waist") != std::string::npos) return 0.06;
  return 0.03;
}

std::string robot_geoms(const robot::RobotModel& model, const std::string& body) {
  const int l = model.link_index(body);
  if (l < 0) return "";
  std::ostringstream out;
  const double r = link_radius(body);
  const char* attrs =
      " group=\"1\" contype=\"1\" conaffinity=\"2\" mass=\"0\" rgba=\"0.7 0.7 0.75 1\"";
  if (body == "torso_link") {
    // Chest up to just below the head, leaving the LiDAR outside every robot geom.
    out << "<geom type=\"capsule\" fromto=\"0 0 0.06 0 0 0.28\" size=\"0.09\"" << attrs << "/>";
    return out.str();
  }
  bool any = false;
  for (size_t c = 0; c < model.links().size(); ++c) {
    const auto& child = model.links()[c];
    if (child.parent != l || child.joint < 0) continue;  // fused fixed children are handled below
    const Eigen::Vector3d t = child.parent_T_joint.translation();
    if (t.norm() < 0.02) continue;
    out << "<geom type=\"capsule\" fromto=\"0 0 0 " << t.x() << " " << t.y() << " " << t.z()
        << "\" size=\"" << r << "\"" << attrs << "/>";
    any = true;
  }
  if (!any) {
    // End of a chain (wrist yaw with the fused palm, finger tips): a sphere a little ahead.
    const bool wrist = body.find("wrist_yaw") != std::string::npos;
    out << "<geom type=\"sphere\" pos=\"" << (wrist ? 0.06 : 0.02) << " 0 0\" size=\""
        << (wrist ? 0.04 : r) << "\"" << attrs << "/>";
  }
  return out.str();
}

// Inserts robot geoms right after each robot body's opening tag in the compiled MJCF.
std::string add_robot_geoms(const robot::RobotModel& model, std::string mjcf) {
  std::string out;
  size_t pos = 0;
  while (true) {
    const size_t b = mjcf.find("<body name=\"", pos);
    if (b == std::string::npos) break;
    const size_t name_start = b + 12;
    const size_t name_end = mjcf.find('"', name_start);
    const size_t tag_end = mjcf.find('>', name_end);
    out += mjcf.substr(pos, tag_end + 1 - pos);
    out += robot_geoms(model, mjcf.substr(name_start, name_end - name_start));
    pos = tag_end + 1;
  }
  return out + mjcf.substr(pos);
}

}  // namespace

void WorldOptions::validate() const {
  if (!(timestep_s > 0 && timestep_s <= 0.01))
    throw std::invalid_argument("timestep_s must be in (0, 0.01]");
  if (!(hold_kp >= 0 && hold_kd >= 0)) throw std::invalid_argument("hold gains must be >= 0");
  if (!(base_armature >= 1 && base_armature <= 1e9))
    throw std::invalid_argument("base_armature must be within 1..1e9");
}

struct World::Impl {
  const robot::RobotModel* model = nullptr;
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::array<int, kNumJoints> qadr{}, dadr{};
  std::array<double, kNumJoints> effort{};
  std::array<MotorTarget, kNumJoints> targets{};
  std::array<double, kNumJoints> hold_q{}, applied{};
  int torso_body = -1, pelvis_body = -1;
  Eigen::Isometry3d torso_T_lidar = Eigen::Isometry3d::Identity();
  double base_x = 0, base_y = 0, base_yaw = 0, base_z = 0.793;
  double last_base_z = 0.793;          // at the previous step: the vertical velocity
  int base_qadr = -1, base_dadr = -1;  // the base's x, y, z, yaw joints (consecutive)
  // Each geom's part in scene_contact(): none, the fixed scene, the robot's trunk or legs, its
  // arms or hands.
  enum class GeomRole : uint8_t { kNone, kFixedScene, kTrunkLegs, kArmsHands };
  std::vector<GeomRole> geom_role;
  WorldOptions options;

  ~Impl() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

World::World(const WorldOptions& options) : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& s = *impl_;
  s.options = options;
  s.model = &robot::RobotModel::g1();
  s.base_z = options.pelvis_height_m;
  // 1. MuJoCo compiles the URDF (pelvis becomes the world); 2. we wrap the robot into a "pelvis"
  // body, the kinematic base: on four joints (x, y, z, yaw) whose position and velocity step()
  // sets to the locomotion's, or a mocap body (WorldOptions::base_on_joints); add defaults and
  // the scene, and compile the MJCF. A mocap body's motion has no velocity for MuJoCo's contacts:
  // a hand moving with it seems to stand still and friction cannot carry what it holds.
  mjModel* urdf = load_from_memory("g1.urdf", robot::RobotModel::g1_urdf_text());
  char tmpl[] = "/tmp/omnidp-sim-XXXXXX.xml";
  const int fd = mkstemps(tmpl, 4);
  if (fd < 0) {
    mj_deleteModel(urdf);
    throw std::runtime_error("cannot create a temporary file for the robot MJCF");
  }
  ::close(fd);
  char error[1024] = "";
  const int saved = mj_saveLastXML(tmpl, urdf, error, sizeof error);
  mj_deleteModel(urdf);
  std::string mjcf = read_file(tmpl);
  std::filesystem::remove(tmpl);
  if (!saved) throw std::runtime_error(std::string("MuJoCo: cannot save the robot MJCF: ") + error);
  const std::string scene =
      !options.scene_xml.empty() ? scene_body(options.scene_xml, "the task's scene")
      : options.scene_file.empty()
          ? scene_body(kDefaultScene, "built-in table scene")
          : scene_body(read_file(options.scene_file), options.scene_file.string());
  mjcf = add_robot_geoms(*s.model, mjcf);
  const size_t wb = mjcf.find("<worldbody>");
  const size_t we = mjcf.rfind("</worldbody>");
  if (wb == std::string::npos || we == std::string::npos)
    throw std::runtime_error("MuJoCo: unexpected robot MJCF (no worldbody)");
  std::ostringstream pelvis;
  if (options.base_on_joints) {
    pelvis << "<worldbody>\n<body name=\"pelvis\" pos=\"0 0 0\">";
    struct BaseJoint {
      const char *name, *type, *axis;
    };
    for (const BaseJoint& j :
         {BaseJoint{"x", "slide", "1 0 0"}, BaseJoint{"y", "slide", "0 1 0"},
          BaseJoint{"z", "slide", "0 0 1"}, BaseJoint{"yaw", "hinge", "0 0 1"}})
      pelvis << "<joint name=\"omnidp_base_" << j.name << "\" type=\"" << j.type << "\" axis=\""
             << j.axis << "\" armature=\"" << options.base_armature
             << "\" damping=\"0\" limited=\"false\"/>";
  } else {
    pelvis << "<worldbody>\n<body name=\"pelvis\" mocap=\"true\" pos=\"0 0 " << s.base_z << "\">";
  }
  pelvis
      << "<geom type=\"capsule\" fromto=\"0 -0.07 -0.03 0 0.07 -0.03\" size=\"0.07\" group=\"1\" "
         "contype=\"1\" conaffinity=\"2\" rgba=\"0.7 0.7 0.75 1\"/>";
  mjcf = mjcf.substr(0, wb) + pelvis.str() + mjcf.substr(wb + 11, we - wb - 11) + "</body>\n" +
         scene + "\n" + mjcf.substr(we);
  const size_t def = mjcf.find("<default/>");
  std::ostringstream head;
  head << "<option timestep=\"" << options.timestep_s << "\"/>\n"
       << "<default><joint damping=\"0.3\" armature=\"0.01\"/></default>";
  if (def != std::string::npos) mjcf.replace(def, 10, head.str());
  s.m = load_from_memory("world.xml", mjcf);
  s.d = mj_makeData(s.m);

  const auto& joints = s.model->joints();
  for (int j = 0; j < kNumJoints; ++j) {
    const int id = mj_name2id(s.m, mjOBJ_JOINT, joints[j].name.c_str());
    if (id < 0) throw std::runtime_error("MuJoCo model lacks joint " + joints[j].name);
    s.qadr[j] = s.m->jnt_qposadr[id];
    s.dadr[j] = s.m->jnt_dofadr[id];
    s.effort[j] = joints[j].effort > 0 ? joints[j].effort : 100.0;
  }
  if (options.base_on_joints) {
    const int bx = mj_name2id(s.m, mjOBJ_JOINT, "omnidp_base_x");
    if (bx < 0) throw std::runtime_error("MuJoCo model lacks the base's joints");
    s.base_qadr = s.m->jnt_qposadr[bx];
    s.base_dadr = s.m->jnt_dofadr[bx];
    s.last_base_z = s.base_z;
    s.d->qpos[s.base_qadr + 2] = s.base_z;
  }
  s.torso_body = mj_name2id(s.m, mjOBJ_BODY, "torso_link");
  if (s.torso_body < 0) throw std::runtime_error("MuJoCo model lacks torso_link");
  s.pelvis_body = mj_name2id(s.m, mjOBJ_BODY, "pelvis");
  if (s.pelvis_body < 0) throw std::runtime_error("MuJoCo model lacks pelvis");
  // mid360_link is fused into torso_link by the URDF import: take its offset from our model.
  const int mid = s.model->require_link("mid360_link");
  s.torso_T_lidar = s.model->links()[mid].parent_T_joint;
  s.geom_role.assign(static_cast<size_t>(s.m->ngeom), Impl::GeomRole::kNone);
  for (int g = 0; g < s.m->ngeom; ++g) {
    const int b = s.m->geom_bodyid[g];
    if (s.m->body_rootid[b] == s.pelvis_body) {
      const char* name = mj_id2name(s.m, mjOBJ_BODY, b);
      const std::string n = name ? name : "";
      const bool arm = n.find("shoulder") != std::string::npos ||
                       n.find("elbow") != std::string::npos ||
                       n.find("wrist") != std::string::npos || n.find("hand") != std::string::npos;
      s.geom_role[static_cast<size_t>(g)] =
          arm ? Impl::GeomRole::kArmsHands : Impl::GeomRole::kTrunkLegs;
    } else if (s.m->body_weldid[b] == 0 && s.m->geom_type[g] != mjGEOM_PLANE) {
      s.geom_role[static_cast<size_t>(g)] = Impl::GeomRole::kFixedScene;
    }
  }
  mj_forward(s.m, s.d);
}

World::~World() = default;

void World::set_base_height(double z_m) {
  if (!std::isfinite(z_m) || z_m <= 0)
    throw std::invalid_argument("base height must be finite and > 0");
  impl_->base_z = z_m;
}

std::array<double, 4> World::base_pose() const {
  return {impl_->base_x, impl_->base_y, impl_->base_z, impl_->base_yaw};
}

void World::step(const std::array<double, 3>& v) {
  Impl& s = *impl_;
  const double dt = s.m->opt.timestep;
  s.base_yaw += v[2] * dt;
  s.base_x += (std::cos(s.base_yaw) * v[0] - std::sin(s.base_yaw) * v[1]) * dt;
  s.base_y += (std::sin(s.base_yaw) * v[0] + std::cos(s.base_yaw) * v[1]) * dt;
  if (s.base_qadr >= 0) {  // the base where the locomotion has it, moving as it moves
    mjtNum* q = s.d->qpos + s.base_qadr;
    mjtNum* qd = s.d->qvel + s.base_dadr;
    q[0] = s.base_x;
    q[1] = s.base_y;
    q[2] = s.base_z;
    q[3] = s.base_yaw;
    qd[0] = std::cos(s.base_yaw) * v[0] - std::sin(s.base_yaw) * v[1];
    qd[1] = std::sin(s.base_yaw) * v[0] + std::cos(s.base_yaw) * v[1];
    // A height change faster than any stand motion (1 m/s) is a placement: no velocity.
    const double vz = (s.base_z - s.last_base_z) / dt;
    qd[2] = std::abs(vz) <= 1.0 ? vz : 0.0;
    qd[3] = v[2];
    s.last_base_z = s.base_z;
  } else {
    s.d->mocap_pos[0] = s.base_x;
    s.d->mocap_pos[1] = s.base_y;
    s.d->mocap_pos[2] = s.base_z;
    s.d->mocap_quat[0] = std::cos(s.base_yaw / 2);
    s.d->mocap_quat[1] = 0;
    s.d->mocap_quat[2] = 0;
    s.d->mocap_quat[3] = std::sin(s.base_yaw / 2);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const double q = s.d->qpos[s.qadr[j]], dq = s.d->qvel[s.dadr[j]];
    const MotorTarget& t = s.targets[j];
    double tau;
    if (t.active) {
      tau = t.tau + t.kp * (t.q - q) + t.kd * (t.dq - dq) +
            t.gravity_compensation * s.d->qfrc_bias[s.dadr[j]];
    } else {
      // Nobody commands it: hold it where it is, compensating gravity (qfrc_bias).
      tau = s.options.hold_kp * (s.hold_q[j] - q) - s.options.hold_kd * dq +
            s.d->qfrc_bias[s.dadr[j]];
    }
    tau = std::clamp(tau, -s.effort[j], s.effort[j]);
    s.applied[j] = tau;
    s.d->qfrc_applied[s.dadr[j]] = tau;
  }
  mj_step(s.m, s.d);
}

double World::time_s() const { return impl_->d->time; }

void World::set_target(int j, const MotorTarget& t) {
  Impl& s = *impl_;
  if (j < 0 || j >= kNumJoints) throw std::out_of_range("joint index");
  if (s.targets[j].active && !t.active) s.hold_q[j] = s.d->qpos[s.qadr[j]];
  s.targets[j] = t;
}

const MotorTarget& World::target(int j) const { return impl_->targets.at(j); }

std::array<double, kNumJoints> World::q() const {
  std::array<double, kNumJoints> out{};
  for (int j = 0; j < kNumJoints; ++j) out[j] = impl_->d->qpos[impl_->qadr[j]];
  return out;
}
std::array<double, kNumJoints> World::dq() const {
  std::array<double, kNumJoints> out{};
  for (int j = 0; j < kNumJoints; ++j) out[j] = impl_->d->qvel[impl_->dadr[j]];
  return out;
}
std::array<double, kNumJoints> World::tau() const { return impl_->applied; }

namespace {
// Orientation (w, x, y, z) of `body` in the world, its angular velocity and specific force in
// its own frame.
void body_imu(const mjModel* m, const mjData* d, int body, std::array<double, 4>& quat,
              std::array<double, 3>& gyro, std::array<double, 3>& acc) {
  for (int i = 0; i < 4; ++i) quat[i] = d->xquat[4 * body + i];
  mjtNum vel[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, body, vel, 1);
  for (int i = 0; i < 3; ++i) gyro[i] = vel[i];
  // Specific force of a body at rest: gravity's reaction in the body frame.
  const mjtNum* r = d->xmat + 9 * body;
  for (int i = 0; i < 3; ++i)
    acc[i] = -(r[0 + i] * m->opt.gravity[0] + r[3 + i] * m->opt.gravity[1] +
               r[6 + i] * m->opt.gravity[2]);
}
}  // namespace

void World::imu(std::array<double, 4>& quat, std::array<double, 3>& gyro,
                std::array<double, 3>& acc) const {
  body_imu(impl_->m, impl_->d, impl_->torso_body, quat, gyro, acc);
}

void World::pelvis_imu(std::array<double, 4>& quat, std::array<double, 3>& gyro,
                       std::array<double, 3>& acc) const {
  body_imu(impl_->m, impl_->d, impl_->pelvis_body, quat, gyro, acc);
}

Eigen::Isometry3d World::lidar_pose(const LidarModel& lidar) const {
  const Impl& s = *impl_;
  Eigen::Isometry3d torso = Eigen::Isometry3d::Identity();
  const mjtNum* r = s.d->xmat + 9 * s.torso_body;
  torso.linear() << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  torso.translation() << s.d->xpos[3 * s.torso_body], s.d->xpos[3 * s.torso_body + 1],
      s.d->xpos[3 * s.torso_body + 2];
  Eigen::Isometry3d pose = torso * s.torso_T_lidar;
  if (lidar.upside_down) pose.rotate(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  return pose;
}

Eigen::Vector3d lidar_direction(const LidarModel& lidar, uint64_t index) {
  // R2 low-discrepancy sequence: never repeats, covers the band evenly, and successive frames
  // sample new directions.
  constexpr double a1 = 0.7548776662466927, a2 = 0.5698402909980532;
  const double u = std::fmod(0.5 + a1 * static_cast<double>(index), 1.0);
  const double v = std::fmod(0.5 + a2 * static_cast<double>(index), 1.0);
  const double az = 2 * std::numbers::pi * u;
  const double s0 = std::sin(lidar.elevation_min_deg * std::numbers::pi / 180);
  const double s1 = std::sin(lidar.elevation_max_deg * std::numbers::pi / 180);
  const double sin_el = s0 + (s1 - s0) * v;  // uniform over the sphere's band
  const double cos_el = std::sqrt(1 - sin_el * sin_el);
  return {cos_el * std::cos(az), cos_el * std::sin(az), sin_el};
}

void World::cast_rays(const LidarModel& lidar, uint64_t first, int n, std::mt19937_64& rng,
                      std::vector<float>& xyz, std::vector<int>* hit_body) const {
  const Impl& s = *impl_;
  const Eigen::Isometry3d pose = lidar_pose(lidar);
  std::normal_distribution<double> noise(0.0, lidar.range_noise_m);
  xyz.assign(static_cast<size_t>(n) * 3, 0.0f);
  if (hit_body) hit_body->assign(static_cast<size_t>(n), -1);
  const mjtNum origin[3] = {pose.translation().x(), pose.translation().y(), pose.translation().z()};
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d dir = lidar_direction(lidar, first + static_cast<uint64_t>(k));
    const Eigen::Vector3d w = pose.linear() * dir;
    const mjtNum vec[3] = {w.x(), w.y(), w.z()};
    int geom = -1;
    // The torso body is excluded: the sensor sits on top of it.
    const mjtNum dist = mj_ray(s.m, s.d, origin, vec, nullptr, 1, s.torso_body, &geom);
    if (dist < 0 || dist > lidar.max_range_m) continue;  // no return: zero point
    const double r = std::max(0.0, dist + noise(rng));
    if (hit_body && r > 0) (*hit_body)[static_cast<size_t>(k)] = s.m->geom_bodyid[geom];
    for (int i = 0; i < 3; ++i)
      xyz[3 * static_cast<size_t>(k) + i] = static_cast<float>(r * dir[i]);
  }
}

World::SceneContact World::scene_contact() const {
  const Impl& s = *impl_;
  using Role = Impl::GeomRole;
  const auto role = [&](int geom) { return s.geom_role[static_cast<size_t>(geom)]; };
  SceneContact out;
  // The trunk's or legs' contact with the greatest normal force (> 0): its two geoms.
  int hardest_robot_geom = -1, hardest_scene_geom = -1;
  double hardest_n = 0;
  for (int i = 0; i < s.d->ncon; ++i) {
    int robot_geom = s.d->contact[i].geom1, scene_geom = s.d->contact[i].geom2;
    if (role(robot_geom) == Role::kFixedScene) std::swap(robot_geom, scene_geom);
    const Role part = role(robot_geom);
    if (role(scene_geom) != Role::kFixedScene ||
        (part != Role::kTrunkLegs && part != Role::kArmsHands))
      continue;
    mjtNum force[6];
    mj_contactForce(s.m, s.d, i, force);  // contact frame: force[0] is the normal
    const double normal_n = std::abs(force[0]);
    if (part == Role::kArmsHands) {
      out.arms_hands_n += normal_n;
      continue;
    }
    out.trunk_legs_n += normal_n;
    if (normal_n > hardest_n) {  // a contact without force (inside the margin) names nothing
      hardest_n = normal_n;
      hardest_robot_geom = robot_geom;
      hardest_scene_geom = scene_geom;
    }
  }
  if (hardest_robot_geom >= 0) {
    const auto body_name = [&](int body) {
      const char* n = mj_id2name(s.m, mjOBJ_BODY, body);
      return n && *n ? std::string(n) : "body " + std::to_string(body);
    };
    out.trunk_legs_hardest.robot_body = body_name(s.m->geom_bodyid[hardest_robot_geom]);
    const char* g = mj_id2name(s.m, mjOBJ_GEOM, hardest_scene_geom);
    const int scene_body = s.m->geom_bodyid[hardest_scene_geom];
    out.trunk_legs_hardest.scene_geom =
        g && *g ? std::string(g)
                : "geom " + std::to_string(hardest_scene_geom) + " of " +
                      (scene_body == 0 ? std::string("the world") : body_name(scene_body));
  }
  return out;
}

int World::body_id(const std::string& body) const {
  const int b = mj_name2id(impl_->m, mjOBJ_BODY, body.c_str());
  if (b < 0) throw std::out_of_range("no body " + body + " in the simulated world");
  return b;
}

double World::geom_top_z(const std::string& name) const {
  const Impl& s = *impl_;
  const int g = mj_name2id(s.m, mjOBJ_GEOM, name.c_str());
  if (g < 0) throw std::out_of_range("no geom " + name);
  return s.d->geom_xpos[3 * g + 2] + s.m->geom_size[3 * g + 2];
}

std::vector<World::FreeBody> World::free_bodies() const {
  const Impl& s = *impl_;
  std::vector<FreeBody> out;
  for (int j = 0; j < s.m->njnt; ++j) {
    if (s.m->jnt_type[j] != mjJNT_FREE) continue;
    const int b = s.m->jnt_bodyid[j];
    const char* name = mj_id2name(s.m, mjOBJ_BODY, b);
    const mjtNum* q = s.d->qpos + s.m->jnt_qposadr[j];
    out.push_back({name ? name : "", {q[0], q[1], q[2]}, {q[3], q[4], q[5], q[6]}});
  }
  return out;
}

void World::place_free_body(const std::string& name, const std::array<double, 3>& pos,
                            const std::array<double, 4>& quat) {
  Impl& s = *impl_;
  const int b = mj_name2id(s.m, mjOBJ_BODY, name.c_str());
  const int j = b < 0 ? -1 : s.m->body_jntadr[b];
  if (j < 0 || s.m->jnt_type[j] != mjJNT_FREE)
    throw std::out_of_range("no movable body " + name + " in the scene");
  mjtNum* q = s.d->qpos + s.m->jnt_qposadr[j];
  for (int i = 0; i < 3; ++i) q[i] = pos[i];
  for (int i = 0; i < 4; ++i) q[3 + i] = quat[i];
  mjtNum* v = s.d->qvel + s.m->jnt_dofadr[j];
  for (int i = 0; i < 6; ++i) v[i] = 0;
  mj_forward(s.m, s.d);
}

const robot::RobotModel& World::model() const { return *impl_->model; }

}  // namespace omnidp::sim
