#pragma once
// A recorder for tests: `domain` on lo, LiDAR on an ephemeral loopback port (the simulator is
// told which), writing into `dir`.

#include <filesystem>

#include "omnidp/recorder/wire_input.hpp"

namespace omnidp::test {

inline recorder::WireRecorderOptions loopback_recorder_options(const std::filesystem::path& dir,
                                                               int domain) {
  recorder::WireRecorderOptions ro;
  ro.out_dir = dir;
  ro.dds.domain_id = domain;
  ro.udp.bind_address = "127.0.0.1";
  ro.udp.point_port = 0;
  ro.udp.imu_port = 0;
  return ro;
}

}  // namespace omnidp::test
