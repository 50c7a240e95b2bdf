#include "omnidp/recorder/wire_input.hpp"

#include <chrono>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/lidar/pointcloud2.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::recorder {

robot::RobotLinkOptions recorder_link_options(const robot::DdsOptions& dds) {
  robot::RobotLinkOptions lo;
  lo.dds = dds;
  lo.observe_commands = true;
  lo.loco_output = robot::LocoOutput::kTopic;  // it sends nothing: no loco service client
  return lo;
}

std::vector<float> pointcloud2_xyz(const robot::PointCloud2& c) {
  std::vector<lidar::Pc2Field> fields;
  for (const auto& f : c.fields) fields.push_back({f.name, f.offset, f.datatype, f.count});
  const lidar::Pc2View view{c.width,        c.height, c.point_step, c.row_step,
                            c.is_bigendian, fields,   c.data};
  std::vector<float> xyz;
  lidar::decode_pointcloud2(view, xyz);
  return xyz;
}

struct WireInput::Impl {
  Recorder& sink;
  robot::RobotLink& link;
  WireInputOptions options;
  std::unique_ptr<lidar::LivoxUdpSource> udp;
};

WireInput::WireInput(Recorder& sink, robot::RobotLink& link, const WireInputOptions& options)
    : impl_(new Impl{sink, link, options, nullptr}) {
  // The callbacks hold the sink, never this input: one in flight while it is destroyed is safe.
  link.on_state([&sink](const robot::RobotState& s) {
    dataset::ProprioSample p;
    p.t_ns = s.t_ns;
    p.receive_t_ns = s.receive_t_ns;
    p.q = s.q;
    p.dq = s.dq;
    p.tau = s.tau;
    p.imu_quat = s.imu_quat;
    p.imu_gyro = s.imu_gyro;
    p.imu_acc = s.imu_acc;
    sink.push(p);
  });
  link.on_command([&sink](const robot::ObservedCommand& c) {
    dataset::CommandSample s;
    s.t_ns = c.t_ns;
    s.q_target = c.q_target;
    s.loco = c.loco;
    s.arm_weight = c.arm_weight;
    s.q_target_all = c.q_target_all;
    s.set_mask = c.set_mask;
    sink.push(s);
  });
  if (options.lidar_input == LidarInput::kLivoxUdp) {
    impl_->udp = std::make_unique<lidar::LivoxUdpSource>(
        options.udp, [&sink, tap = options.cloud_tap](lidar::HostFrame&& f) {
          if (tap) tap(f.t_ns, f.frame.points.xyz);
          sink.push_cloud(f.t_ns, f.frame.points.xyz);
        });
  } else {
    link.on_point_cloud(options.pointcloud2_topic,
                        [&sink, tap = options.cloud_tap](const robot::PointCloud2& c, int64_t t) {
                          std::vector<float> xyz;
                          try {
                            xyz = pointcloud2_xyz(c);
                          } catch (const lidar::LidarError&) {
                            sink.count_invalid_cloud();
                            return;
                          }
                          if (tap) tap(t, xyz);
                          sink.push_cloud(t, xyz);
                        });
  }
  sink.set_input(this);
}

WireInput::~WireInput() {
  impl_->sink.set_input(nullptr);  // waits for a read of our counters in progress
  impl_->udp.reset();              // its thread joined: no more clouds
  impl_->link.on_state({});
  impl_->link.on_command({});
}

InputCounters WireInput::counters() const {
  InputCounters c;
  if (impl_->udp) {
    c.livox = impl_->udp->stats();
    c.livox_crc_checked = impl_->options.udp.decoder.verify_crc;
  }
  c.arm_sdk = impl_->link.stats(robot::topic::kArmSdk);
  c.lowcmd = impl_->link.stats(robot::topic::kLowCmd);
  return c;
}

uint16_t WireInput::lidar_port() const { return impl_->udp ? impl_->udp->point_port() : 0; }
uint16_t WireInput::imu_port() const { return impl_->udp ? impl_->udp->imu_port() : 0; }

void WireRecorderOptions::validate() const {
  RecorderOptions::validate();
  dds.validate();
}

namespace {
const WireRecorderOptions& validated(const WireRecorderOptions& o) {
  o.validate();
  return o;
}
}  // namespace

WireRecorder::WireRecorder(const WireRecorderOptions& options)
    : Recorder(validated(options), robot::RobotModel::g1().joint_names()),
      link_(std::make_unique<robot::RobotLink>(recorder_link_options(options.dds))),
      input_(std::make_unique<WireInput>(*this, *link_, options)) {}

std::vector<std::string> WireRecorder::unheard(const std::vector<std::string>& command_topics,
                                               bool hands) const {
  std::vector<std::string> out;
  const robot::Staleness st = link_->staleness(omnidp::host_time_ns());
  if (st.body) out.push_back(std::string("the joint state (") + robot::topic::kLowState + ")");
  if (hands && st.left_hand)
    out.push_back(std::string("the left hand's state (") + robot::topic::kLeftHandState + ")");
  if (hands && st.right_hand)
    out.push_back(std::string("the right hand's state (") + robot::topic::kRightHandState + ")");
  for (const auto& t : command_topics)
    if (link_->stats(t).matched_writers < 1) out.push_back("the commands on " + t);
  return out;
}

std::vector<std::string> WireRecorder::wait_until_heard(
    const std::vector<std::string>& command_topics, bool hands, double timeout_s,
    const std::atomic<bool>& stop) const {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(timeout_s));
  for (;;) {
    auto missing = unheard(command_topics, hands);
    if (missing.empty() || stop || std::chrono::steady_clock::now() >= end) return missing;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // discovery: no event to wait on
  }
}

WireRecorder::~WireRecorder() {
  try {
    stop_episode();  // while the input's counters can still be read
  } catch (...) {
  }
  input_.reset();
  link_.reset();
}

}  // namespace omnidp::recorder
