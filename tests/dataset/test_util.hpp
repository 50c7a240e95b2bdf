#pragma once
// Helpers of the dataset tests: joint names, helper processes (TempDir: test_support.hpp).

#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnidp/robot/robot_model.hpp"
#include "test_support.hpp"

namespace omnidp::test {

/// The episode joint names, from the G1 URDF.
inline std::vector<std::string> g1_joint_names() { return robot::RobotModel::g1().joint_names(); }

/// Runs a shell command and returns its stdout; throws if it exits non-zero.
inline std::string run_command(const std::string& cmd) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("popen failed: " + cmd);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  if (rc != 0) throw std::runtime_error("command failed (" + std::to_string(rc) + "): " + cmd);
  return out;
}

#ifdef OMNIDP_FIXTURE_BIN
/// Writes a finalized fixture episode of `frames` frames into `dir`; returns its path.
inline std::filesystem::path write_fixture(const std::filesystem::path& dir, int frames,
                                           bool mm = false) {
  std::string out = run_command(std::string(OMNIDP_FIXTURE_BIN) + " write " + dir.string() + " " +
                                std::to_string(frames) + (mm ? " mm" : ""));
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}
#endif

}  // namespace omnidp::test
