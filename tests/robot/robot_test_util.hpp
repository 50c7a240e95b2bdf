#pragma once
// Helpers of the robot tests: temp dirs, loopback DDS options, child processes.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "omnidp/robot/dds_wire.hpp"
#include "test_support.hpp"

namespace omnidp::test {

/// A DDS domain for one test: tests run in parallel, each on its own domain.

inline robot::DdsOptions loopback_options(int domain) {
  robot::DdsOptions o;
  o.domain_id = domain;
  o.iface = "lo";
  o.participant_name = "omnidp-test";
  return o;
}

/// CYCLONEDDS_URI=... for the loopback-only CycloneDDS configuration we ship.
inline std::string cyclone_environment() {
  return std::string("CYCLONEDDS_URI=file://") + OMNIDP_CYCLONE_CONFIG;
}

/// Runs a program with one extra environment variable, capturing its stdout.
class ChildProcess {
 public:
  ChildProcess(std::vector<std::string> argv, const std::string& env) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      std::string e = env;
      ::putenv(e.data());
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) ::close(out_);
  }
  /// Waits for the exit and returns everything it printed.
  std::string wait_output() {
    std::string out;
    char buf[4096];
    ssize_t n;
    while ((n = ::read(out_, buf, sizeof buf)) > 0) out.append(buf, n);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return out;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
};

}  // namespace omnidp::test
