#pragma once
// Generated Fast DDS types <-> our plain messages. Private to robot/.

#include "omnidp/robot/unitree_types.hpp"
#include "omnidp_msgs.h"
#include "sensor_msgs.h"
#include "unitree_api.h"
#include "unitree_hg.h"

namespace omnidp::robot::detail {

namespace hg = unitree_hg::msg::dds_;

void to_plain(const hg::LowState_& in, LowState& out);
void to_plain(const hg::LowCmd_& in, LowCommand& out);
void to_plain(const hg::HandState_& in, HandState& out);
void to_plain(const hg::HandCmd_& in, HandCommand& out);
void to_plain(const sensor_msgs::msg::dds_::PointCloud2_& in, PointCloud2& out);
void to_plain(const omnidp::msg::dds_::LocoCommand_& in, LocoCommandMessage& out);
void to_plain(const unitree_api::msg::dds_::Request_& in, ApiRequest& out);
void to_plain(const unitree_api::msg::dds_::Response_& in, ApiResponse& out);

void to_dds(const LowState& in, hg::LowState_& out);
void to_dds(const LowCommand& in, hg::LowCmd_& out);
void to_dds(const HandState& in, hg::HandState_& out);
void to_dds(const HandCommand& in, hg::HandCmd_& out);
void to_dds(const PointCloud2& in, sensor_msgs::msg::dds_::PointCloud2_& out);
void to_dds(const LocoCommandMessage& in, omnidp::msg::dds_::LocoCommand_& out);
void to_dds(const ApiRequest& in, unitree_api::msg::dds_::Request_& out);
void to_dds(const ApiResponse& in, unitree_api::msg::dds_::Response_& out);

}  // namespace omnidp::robot::detail
