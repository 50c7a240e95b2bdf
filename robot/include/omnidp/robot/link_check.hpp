#pragma once
// The start-up self-check behind `omnidp doctor`: is the robot (or simulator) on the wire?

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "omnidp/robot/dds_wire.hpp"

namespace omnidp::robot {

/// Arrival statistics of one topic during the check.
struct TopicArrival {
  std::string topic;
  uint64_t samples = 0;       // valid samples
  double rate_hz = 0;         // over the samples' receive times
  double first_after_s = -1;  // delay of the first sample after the start; -1: none
  TopicStats stats;           // drops (CRC, invalid) and matched writers
};

struct LinkReport {
  std::string interface_address;
  int domain_id = 0;
  double listened_s = 0;
  std::vector<TopicArrival> states;    // rt/lowstate, rt/dex3/left/state, rt/dex3/right/state
  std::vector<TopicArrival> commands;  // rt/arm_sdk, rt/lowcmd: what other programs send (CRC
                                       // counted: rt/arm_sdk accepts none, rt/lowcmd requires it)
  int mode_machine = -1;               // from the last rt/lowstate; -1: none
  int lowcmd_writers = 0;              // other programs publishing rt/lowcmd
  int arm_sdk_writers = 0;             // ... and rt/arm_sdk
  // The locomotion service (rt/api/sport): asked GetFsmId at the end of the listening.
  bool loco_answered = false;
  int loco_fsm_id = -1;                                              // -1: no answer
  double loco_answer_ms = std::numeric_limits<double>::quiet_NaN();  // GetFsmId round trip
  std::vector<std::string> problems;  // each a sentence with what to check
  std::vector<std::string> warnings;
  bool ok() const { return problems.empty(); }
};

/// Listens for `listen_s` seconds and reports. Throws DdsError if DDS cannot start.
LinkReport check_link(const DdsOptions& options, double listen_s);

}  // namespace omnidp::robot
