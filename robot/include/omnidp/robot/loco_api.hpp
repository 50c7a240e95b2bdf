#pragma once
// The G1's locomotion service as unitree_sdk2 defines it (include/unitree/robot/g1/loco/ and
// include/unitree/robot/internal/internal_error.hpp, commit 21d0a3b): service name, API ids,
// JSON parameters, error codes and FSM ids. Pure functions, no I/O.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace omnidp::robot::loco {

inline constexpr const char* kServiceName = "sport";
inline constexpr const char* kApiVersion = "1.0.0.0";

/// API ids (getters answer {"data": value}; setters take {"data": value} but SetVelocity).
enum ApiId : int32_t {
  kGetFsmId = 7001,
  kGetFsmMode = 7002,
  kGetBalanceMode = 7003,
  kGetSwingHeight = 7004,
  kGetStandHeight = 7005,
  kGetPhase = 7006,  // deprecated in the SDK
  kSetFsmId = 7101,
  kSetBalanceMode = 7102,
  kSetSwingHeight = 7103,
  kSetStandHeight = 7104,  // {"data": h}; the SDK's HighStand sends UINT32_MAX, LowStand 0
  kSetVelocity = 7105,     // {"velocity": [vx, vy, omega], "duration": d} [m/s, m/s, rad/s, s]
  kSetArmTask = 7106,
  kSetSpeedMode = 7107,
  kSwitchToUserCtrl = 7110,
  kSwitchToInternalCtrl = 7111,
};

/// Status codes: 0 success; 3001..3207 the SDK's RPC layer; 7301..7303 the loco service.
enum Code : int32_t {
  kOk = 0,
  kErrUnknown = 3001,
  kErrClientSend = 3102,
  kErrClientApiNotRegistered = 3103,
  kErrClientTimeout = 3104,
  kErrClientApiNotMatch = 3105,
  kErrClientData = 3106,
  kErrClientLeaseInvalid = 3107,
  kErrServerSend = 3201,
  kErrServerInternal = 3202,
  kErrServerNotImplemented = 3203,
  kErrServerParameter = 3204,
  kErrServerLeaseDenied = 3205,
  kErrServerLeaseNotExist = 3206,
  kErrServerLeaseExist = 3207,
  kErrLocoStateNotAvailable = 7301,
  kErrInvalidFsmId = 7302,
  kErrInvalidTaskId = 7303,
};

/// "rt/api/" + service + "/request" (or "/response"), unitree_sdk2's channel names.
std::string request_topic(const std::string& service = kServiceName);
std::string response_topic(const std::string& service = kServiceName);

/// "SetVelocity (7105)"; "api 1234" for ids the G1's loco client does not have.
std::string api_name(int64_t api_id);
/// The SDK's text of a status code ("Call api timeout error."); "" for codes it does not list.
std::string code_text(int32_t code);
/// What an FSM id is, from the SDK's LocoClient (Damp 1, Start 500, ...): "damp"; "" unknown.
std::string fsm_name(int fsm_id);
/// FSM ids in which the G1 walks from velocity commands: 500, 501, 801 (unitree_sdk2's
/// g1_arm_action_example names these as its controller's walking states).
bool is_walking_fsm(int fsm_id);

/// "not in a walking mode (FSM id 1, damp)": the one wording every message about it uses.
std::string not_walking_text(int fsm_id);

/// The SDK's SetVelocity parameter: {"velocity":[vx,vy,omega],"duration":d}.
struct VelocityParameter {
  std::array<double, 3> velocity{};  // vx, vy [m/s] in the pelvis frame, omega [rad/s]
  double duration_s = 1.0;           // how long the robot keeps walking at it [s]
};
std::string velocity_parameter(const VelocityParameter& p);
/// When a SetVelocity received at `received_ns` stops being in force [ns] (durations capped at
/// 10^6 s, so the SDK's "continuous" 864000 s fits int64).
int64_t velocity_end_ns(const VelocityParameter& p, int64_t received_ns);
/// nullopt (and `why`) unless the JSON has a 3-number "velocity" and a number "duration", all
/// finite, duration >= 0.
std::optional<VelocityParameter> parse_velocity_parameter(const std::string& json,
                                                          std::string* why = nullptr);
/// {"data": value} as the SDK's JsonizeDataInt / JsonizeDataFloat write it.
std::string data_parameter(int value);
std::string data_parameter(double value);
/// The number in {"data": value}; nullopt for anything else.
std::optional<double> parse_data_number(const std::string& json);

/// One line for an unsuccessful call, e.g. "SetVelocity (7105) refused by the robot: code 7301
/// (LocoState not available.); the robot is in FSM id 1 (damp), not a walking mode: use the
/// remote to enter it". `fsm_id` (if the robot answered GetFsmId) adds the walking-mode hint.
std::string describe_failure(int64_t api_id, int32_t code, std::optional<int> fsm_id = std::nullopt,
                             const std::string& service = kServiceName);

}  // namespace omnidp::robot::loco
