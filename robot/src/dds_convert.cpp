#include "dds_convert.hpp"

namespace omnidp::robot::detail {
namespace {

void imu_in(const hg::IMUState_& in, ImuState& out) {
  out.quaternion = in.quaternion();
  out.gyroscope = in.gyroscope();
  out.accelerometer = in.accelerometer();
  out.rpy = in.rpy();
  out.temperature = in.temperature();
}
void imu_out(const ImuState& in, hg::IMUState_& out) {
  out.quaternion(in.quaternion);
  out.gyroscope(in.gyroscope);
  out.accelerometer(in.accelerometer);
  out.rpy(in.rpy);
  out.temperature(in.temperature);
}
void motor_in(const hg::MotorState_& in, MotorState& out) {
  out.mode = in.mode();
  out.q = in.q();
  out.dq = in.dq();
  out.ddq = in.ddq();
  out.tau_est = in.tau_est();
  out.temperature = in.temperature();
  out.vol = in.vol();
  out.sensor = in.sensor();
  out.motorstate = in.motorstate();
  out.reserve = in.reserve();
}
void motor_out(const MotorState& in, hg::MotorState_& out) {
  out.mode(in.mode);
  out.q(in.q);
  out.dq(in.dq);
  out.ddq(in.ddq);
  out.tau_est(in.tau_est);
  out.temperature(in.temperature);
  out.vol(in.vol);
  out.sensor(in.sensor);
  out.motorstate(in.motorstate);
  out.reserve(in.reserve);
}
void cmd_in(const hg::MotorCmd_& in, MotorCommand& out) {
  out.mode = in.mode();
  out.q = in.q();
  out.dq = in.dq();
  out.tau = in.tau();
  out.kp = in.kp();
  out.kd = in.kd();
  out.reserve = in.reserve();
}
void cmd_out(const MotorCommand& in, hg::MotorCmd_& out) {
  out.mode(in.mode);
  out.q(in.q);
  out.dq(in.dq);
  out.tau(in.tau);
  out.kp(in.kp);
  out.kd(in.kd);
  out.reserve(in.reserve);
}

}  // namespace

void to_plain(const hg::LowState_& in, LowState& out) {
  out.version = in.version();
  out.mode_pr = in.mode_pr();
  out.mode_machine = in.mode_machine();
  out.tick = in.tick();
  imu_in(in.imu_state(), out.imu_state);
  for (int i = 0; i < kMotorSlots; ++i) motor_in(in.motor_state()[i], out.motor_state[i]);
  out.wireless_remote = in.wireless_remote();
  out.reserve = in.reserve();
  out.crc = in.crc();
}

void to_dds(const LowState& in, hg::LowState_& out) {
  out.version(in.version);
  out.mode_pr(in.mode_pr);
  out.mode_machine(in.mode_machine);
  out.tick(in.tick);
  imu_out(in.imu_state, out.imu_state());
  for (int i = 0; i < kMotorSlots; ++i) motor_out(in.motor_state[i], out.motor_state()[i]);
  out.wireless_remote(in.wireless_remote);
  out.reserve(in.reserve);
  out.crc(in.crc);
}

void to_plain(const hg::LowCmd_& in, LowCommand& out) {
  out.mode_pr = in.mode_pr();
  out.mode_machine = in.mode_machine();
  for (int i = 0; i < kMotorSlots; ++i) cmd_in(in.motor_cmd()[i], out.motor_cmd[i]);
  out.reserve = in.reserve();
  out.crc = in.crc();
}

void to_dds(const LowCommand& in, hg::LowCmd_& out) {
  out.mode_pr(in.mode_pr);
  out.mode_machine(in.mode_machine);
  for (int i = 0; i < kMotorSlots; ++i) cmd_out(in.motor_cmd[i], out.motor_cmd()[i]);
  out.reserve(in.reserve);
  out.crc(in.crc);
}

void to_plain(const hg::HandState_& in, HandState& out) {
  out.motor_state.resize(in.motor_state().size());
  for (size_t i = 0; i < out.motor_state.size(); ++i)
    motor_in(in.motor_state()[i], out.motor_state[i]);
  out.press_sensor_state.resize(in.press_sensor_state().size());
  for (size_t i = 0; i < out.press_sensor_state.size(); ++i) {
    const auto& p = in.press_sensor_state()[i];
    out.press_sensor_state[i] = {p.pressure(), p.temperature(), p.lost(), p.reserve()};
  }
  imu_in(in.imu_state(), out.imu_state);
  out.power_v = in.power_v();
  out.power_a = in.power_a();
  out.system_v = in.system_v();
  out.device_v = in.device_v();
  out.error = in.error();
  out.reserve = in.reserve();
}

void to_dds(const HandState& in, hg::HandState_& out) {
  out.motor_state().resize(in.motor_state.size());
  for (size_t i = 0; i < in.motor_state.size(); ++i)
    motor_out(in.motor_state[i], out.motor_state()[i]);
  out.press_sensor_state().resize(in.press_sensor_state.size());
  for (size_t i = 0; i < in.press_sensor_state.size(); ++i) {
    auto& p = out.press_sensor_state()[i];
    p.pressure(in.press_sensor_state[i].pressure);
    p.temperature(in.press_sensor_state[i].temperature);
    p.lost(in.press_sensor_state[i].lost);
    p.reserve(in.press_sensor_state[i].reserve);
  }
  imu_out(in.imu_state, out.imu_state());
  out.power_v(in.power_v);
  out.power_a(in.power_a);
  out.system_v(in.system_v);
  out.device_v(in.device_v);
  out.error(in.error);
  out.reserve(in.reserve);
}

void to_plain(const hg::HandCmd_& in, HandCommand& out) {
  out.motor_cmd.resize(in.motor_cmd().size());
  for (size_t i = 0; i < out.motor_cmd.size(); ++i) cmd_in(in.motor_cmd()[i], out.motor_cmd[i]);
  out.reserve = in.reserve();
}

void to_dds(const HandCommand& in, hg::HandCmd_& out) {
  out.motor_cmd().resize(in.motor_cmd.size());
  for (size_t i = 0; i < in.motor_cmd.size(); ++i) cmd_out(in.motor_cmd[i], out.motor_cmd()[i]);
  out.reserve(in.reserve);
}

void to_plain(const sensor_msgs::msg::dds_::PointCloud2_& in, PointCloud2& out) {
  out.stamp_sec = in.header().stamp().sec();
  out.stamp_nanosec = in.header().stamp().nanosec();
  out.frame_id = in.header().frame_id();
  out.height = in.height();
  out.width = in.width();
  out.fields.resize(in.fields().size());
  for (size_t i = 0; i < out.fields.size(); ++i) {
    const auto& f = in.fields()[i];
    out.fields[i] = {f.name(), f.offset(), f.datatype(), f.count()};
  }
  out.is_bigendian = in.is_bigendian();
  out.point_step = in.point_step();
  out.row_step = in.row_step();
  out.data = in.data();
  out.is_dense = in.is_dense();
}

void to_dds(const PointCloud2& in, sensor_msgs::msg::dds_::PointCloud2_& out) {
  out.header().stamp().sec(in.stamp_sec);
  out.header().stamp().nanosec(in.stamp_nanosec);
  out.header().frame_id(in.frame_id);
  out.height(in.height);
  out.width(in.width);
  out.fields().resize(in.fields.size());
  for (size_t i = 0; i < in.fields.size(); ++i) {
    auto& f = out.fields()[i];
    f.name(in.fields[i].name);
    f.offset(in.fields[i].offset);
    f.datatype(in.fields[i].datatype);
    f.count(in.fields[i].count);
  }
  out.is_bigendian(in.is_bigendian);
  out.point_step(in.point_step);
  out.row_step(in.row_step);
  out.data(in.data);
  out.is_dense(in.is_dense);
}

void to_plain(const omnidp::msg::dds_::LocoCommand_& in, LocoCommandMessage& out) {
  out = {in.t_ns(), in.vx(), in.vy(), in.dyaw(), in.height()};
}

void to_dds(const LocoCommandMessage& in, omnidp::msg::dds_::LocoCommand_& out) {
  out.t_ns(in.t_ns);
  out.vx(in.vx);
  out.vy(in.vy);
  out.dyaw(in.dyaw);
  out.height(in.height);
}

void to_plain(const unitree_api::msg::dds_::Request_& in, ApiRequest& out) {
  const auto& h = in.header();
  out.id = h.identity().id();
  out.api_id = h.identity().api_id();
  out.lease_id = h.lease().id();
  out.priority = h.policy().priority();
  out.noreply = h.policy().noreply();
  out.parameter = in.parameter();
  out.binary = in.binary();
}

void to_plain(const unitree_api::msg::dds_::Response_& in, ApiResponse& out) {
  const auto& h = in.header();
  out.id = h.identity().id();
  out.api_id = h.identity().api_id();
  out.code = h.status().code();
  out.data = in.data();
  out.binary = in.binary();
}

void to_dds(const ApiRequest& in, unitree_api::msg::dds_::Request_& out) {
  auto& h = out.header();
  h.identity().id(in.id);
  h.identity().api_id(in.api_id);
  h.lease().id(in.lease_id);
  h.policy().priority(in.priority);
  h.policy().noreply(in.noreply);
  out.parameter(in.parameter);
  out.binary(in.binary);
}

void to_dds(const ApiResponse& in, unitree_api::msg::dds_::Response_& out) {
  auto& h = out.header();
  h.identity().id(in.id);
  h.identity().api_id(in.api_id);
  h.status().code(in.code);
  out.data(in.data);
  out.binary(in.binary);
}

}  // namespace omnidp::robot::detail
