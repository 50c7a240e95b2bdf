#pragma once
// A recorder for tests: `domain` on lo, LiDAR on an ephemeral loopback port (the simulator is
// told which), writing into `dir`.

#include <filesystem>

#include "omnidp/recorder/wire_input.hpp"
#include "test_support.hpp"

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

/// A recorder's warnings (on_warning), collected until destroyed, then unhooked.
class RecorderWarnings : public MessageLog {
 public:
  explicit RecorderWarnings(recorder::Recorder& rec) : rec_(rec) { rec.on_warning(sink()); }
  ~RecorderWarnings() { rec_.on_warning(nullptr); }
  RecorderWarnings(const RecorderWarnings&) = delete;
  RecorderWarnings& operator=(const RecorderWarnings&) = delete;

 private:
  recorder::Recorder& rec_;
};

}  // namespace omnidp::test
