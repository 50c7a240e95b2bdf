#include "omnidp/robot/loco_api.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace omnidp::robot::loco {

std::string request_topic(const std::string& service) { return "rt/api/" + service + "/request"; }
std::string response_topic(const std::string& service) { return "rt/api/" + service + "/response"; }

std::string api_name(int64_t api_id) {
  const char* name = nullptr;
  switch (api_id) {
    case kGetFsmId:
      name = "GetFsmId";
      break;
    case kGetFsmMode:
      name = "GetFsmMode";
      break;
    case kGetBalanceMode:
      name = "GetBalanceMode";
      break;
    case kGetSwingHeight:
      name = "GetSwingHeight";
      break;
    case kGetStandHeight:
      name = "GetStandHeight";
      break;
    case kGetPhase:
      name = "GetPhase";
      break;
    case kSetFsmId:
      name = "SetFsmId";
      break;
    case kSetBalanceMode:
      name = "SetBalanceMode";
      break;
    case kSetSwingHeight:
      name = "SetSwingHeight";
      break;
    case kSetStandHeight:
      name = "SetStandHeight";
      break;
    case kSetVelocity:
      name = "SetVelocity";
      break;
    case kSetArmTask:
      name = "SetArmTask";
      break;
    case kSetSpeedMode:
      name = "SetSpeedMode";
      break;
    case kSwitchToUserCtrl:
      name = "SwitchToUserCtrl";
      break;
    case kSwitchToInternalCtrl:
      name = "SwitchToInternalCtrl";
      break;
    default:
      return "api " + std::to_string(api_id);
  }
  return std::string(name) + " (" + std::to_string(api_id) + ")";
}

std::string code_text(int32_t code) {
  switch (code) {
    case kOk:
      return "Success.";
    case kErrUnknown:
      return "Unknown error.";
    case kErrClientSend:
      return "Send request error.";
    case kErrClientApiNotRegistered:
      return "Api is not registed.";
    case kErrClientTimeout:
      return "Call api timeout error.";
    case kErrClientApiNotMatch:
      return "Response api not match error.";
    case kErrClientData:
      return "Response data error.";
    case kErrClientLeaseInvalid:
      return "Lease is invalid.";
    case kErrServerSend:
      return "Send response error.";
    case kErrServerInternal:
      return "Server internal error.";
    case kErrServerNotImplemented:
      return "Api not implement error.";
    case kErrServerParameter:
      return "Api parameter error.";
    case kErrServerLeaseDenied:
      return "Request denied by lease.";
    case kErrServerLeaseNotExist:
      return "Lease not exist in server cache.";
    case kErrServerLeaseExist:
      return "Lease is already exist in server cache.";
    case kErrLocoStateNotAvailable:
      return "LocoState not available.";
    case kErrInvalidFsmId:
      return "Invalid fsm id.";
    case kErrInvalidTaskId:
      return "Invalid task id.";
    default:
      return "";
  }
}

std::string fsm_name(int fsm_id) {
  switch (fsm_id) {
    case 0:
      return "zero torque";
    case 1:
      return "damp";
    case 2:
      return "squat";
    case 3:
      return "sit";
    case 4:
      return "stand up";
    case 200:
      return "start (older firmware)";
    case 500:
      return "walking (start)";
    case 501:
      return "walking";
    case 801:
      return "walking (801)";
    default:
      return "";
  }
}

bool is_walking_fsm(int fsm_id) { return fsm_id == 500 || fsm_id == 501 || fsm_id == 801; }

namespace {
bool finite_number(const nlohmann::json& j) {
  return j.is_number() && std::isfinite(j.get<double>());
}
}  // namespace

std::string velocity_parameter(const VelocityParameter& p) {
  nlohmann::json j;
  j["velocity"] = {p.velocity[0], p.velocity[1], p.velocity[2]};
  j["duration"] = p.duration_s;
  return j.dump();
}

std::optional<VelocityParameter> parse_velocity_parameter(const std::string& text,
                                                          std::string* why) {
  auto fail = [why](const std::string& w) -> std::optional<VelocityParameter> {
    if (why) *why = w;
    return std::nullopt;
  };
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("parameter is not a JSON object");
  if (!j.contains("velocity") || !j["velocity"].is_array() || j["velocity"].size() != 3)
    return fail("\"velocity\" must be an array of 3 numbers [vx, vy, omega]");
  VelocityParameter p;
  for (int i = 0; i < 3; ++i) {
    if (!finite_number(j["velocity"][i])) return fail("\"velocity\" must hold finite numbers");
    p.velocity[i] = j["velocity"][i].get<double>();
  }
  if (!j.contains("duration") || !finite_number(j["duration"]) || j["duration"].get<double>() < 0)
    return fail("\"duration\" must be a finite number >= 0 [s]");
  p.duration_s = j["duration"].get<double>();
  return p;
}

std::string data_parameter(int value) { return nlohmann::json{{"data", value}}.dump(); }
std::string data_parameter(double value) { return nlohmann::json{{"data", value}}.dump(); }

std::optional<double> parse_data_number(const std::string& text) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("data") || !finite_number(j["data"]))
    return std::nullopt;
  return j["data"].get<double>();
}

std::string describe_failure(int64_t api_id, int32_t code, std::optional<int> fsm_id,
                             const std::string& service) {
  std::string s = api_name(api_id);
  if (code == kErrClientTimeout) {
    s += ": no answer on rt/api/" + service +
         "/response within the timeout (is the robot's locomotion "
         "service running? `omnidp sim` serves it)";
    return s;
  }
  const std::string text = code_text(code);
  s += " refused by the robot: code " + std::to_string(code) +
       (text.empty() ? "" : " (" + text + ")");
  if (fsm_id && !is_walking_fsm(*fsm_id))
    s += "; the robot is " + not_walking_text(*fsm_id) + ": use the remote to enter it";
  return s;
}

std::string not_walking_text(int fsm_id) {
  const std::string name = fsm_name(fsm_id);
  return "not in a walking mode (FSM id " + std::to_string(fsm_id) +
         (name.empty() ? "" : ", " + name) + ")";
}

int64_t velocity_end_ns(const VelocityParameter& p, int64_t received_ns) {
  return received_ns + static_cast<int64_t>(std::min(p.duration_s, 1e6) * 1e9);
}

}  // namespace omnidp::robot::loco
