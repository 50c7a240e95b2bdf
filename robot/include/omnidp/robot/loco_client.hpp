#pragma once
// A client of the G1's locomotion service over DDS, as unitree_sdk2's g1::LocoClient talks to it:
// unitree_api Request_ on rt/api/sport/request, answers on rt/api/sport/response matched by the
// request id (every client sees every answer). Blocking calls for set-up, non-blocking sends
// for the control loop (their answers and time-outs are collected by poll()).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnidp/robot/dds_wire.hpp"
#include "omnidp/robot/loco_api.hpp"

namespace omnidp::robot {

struct LocoClientOptions {
  std::string service = loco::kServiceName;
  int64_t timeout_ns = 1'000'000'000;  // an unanswered request fails after this (the SDK's 1 s)
};

/// An answer, or the time-out of a request that got none (code 3104, as the SDK's client).
struct LocoReply {
  int64_t id = 0;
  int64_t api_id = 0;
  int32_t code = loco::kErrClientTimeout;
  std::string data;     // JSON; empty for a time-out
  int64_t sent_ns = 0;  // host clock (omnidp::host_time_ns) when the request was written [ns]
  bool ok() const { return code == loco::kOk; }
};

struct LocoClientStats {
  uint64_t sent = 0;
  uint64_t answered = 0;  // answers to our requests
  uint64_t failed = 0;    // answered with a non-zero code
  uint64_t timed_out = 0;
  uint64_t other_answers = 0;  // answers to other clients' requests (ignored)
};

/// A call the robot refused or never answered; what() is one line (loco::describe_failure).
class LocoError : public std::runtime_error {
 public:
  LocoError(const std::string& what, int32_t status) : std::runtime_error(what), code(status) {}
  int32_t code;
};

class LocoClient {
 public:
  /// Subscribes to the service's response topic on `wire` (which must outlive the client).
  explicit LocoClient(DdsWire& wire, const LocoClientOptions& options = {});
  ~LocoClient();
  LocoClient(const LocoClient&) = delete;
  LocoClient& operator=(const LocoClient&) = delete;

  /// Waits (up to `timeout_ns`) until the service answers: discovery on both sides (we see only
  /// ours), then GetFsmId asked every 0.1 s. Returns that answer, or a time-out (code 3104).
  LocoReply wait_for_service(int64_t timeout_ns);
  /// Sends and waits for the answer (or the time-out). Never throws for the robot's answer.
  LocoReply call(int32_t api_id, const std::string& parameter);
  LocoReply call(int32_t api_id, const std::string& parameter, int64_t timeout_ns);
  /// Sends without waiting; returns the request id (0: the DDS write failed, counted as a
  /// failed reply with code 3102). The reply comes from poll().
  int64_t send(int32_t api_id, const std::string& parameter);
  /// Replies to send()s that came since the last poll, and the time-outs due at `now_ns`
  /// (host clock, omnidp::host_time_ns), oldest first.
  std::vector<LocoReply> poll(int64_t now_ns);

  /// Throwing shorthands (LocoError with one line; a refused SetVelocity also asks GetFsmId).
  void set_velocity(double vx, double vy, double omega, double duration_s);
  void set_stand_height(double height);
  void set_fsm_id(int fsm_id);
  int fsm_id();
  double stand_height();

  /// describe_failure for a failed reply; asks the robot's FSM id (blocking) when a walking
  /// command was refused, to say whether it is in a walking mode.
  std::string describe(const LocoReply& reply);

  LocoClientStats stats() const;
  const LocoClientOptions& options() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;  // shared with the wire's response reader, which may outlive us
};

}  // namespace omnidp::robot
