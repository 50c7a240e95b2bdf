#include "omnidp/xr/xr_message.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

namespace omnidp::xr {

using nlohmann::json;
using xr::XrController;
using xr::XrFrame;
using xr::XrPose;

namespace {
constexpr double kMaxTrackedPositionM = 100;

double number(const json& j, const std::string& where) {
  if (!j.is_number())
    throw XrError(where + ": expected a number, got " + std::string(j.type_name()));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw XrError(where + ": not finite");
  return v;
}

template <size_t N>
std::array<double, N> numbers(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != N)
    throw XrError(where + ": expected an array of " + std::to_string(N) + " numbers");
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) out[i] = number(j[i], where + "[" + std::to_string(i) + "]");
  return out;
}

// {"p": [x, y, z], "q": [x, y, z, w]} inside `j`; neither present: untracked.
XrPose pose_fields(const json& j, const std::string& where) {
  XrPose out;
  const bool has_p = j.contains("p"), has_q = j.contains("q");
  if (!has_p && !has_q) return out;
  if (!has_p || !has_q) throw XrError(where + ": needs both \"p\" and \"q\"");
  const auto p = numbers<3>(j["p"], where + ".p");
  // A headset tracks a room: a position this far out is no pose (and 1e308 would overflow the
  // head-relative transform into inf / NaN).
  for (size_t i = 0; i < 3; ++i)
    if (std::abs(p[i]) > kMaxTrackedPositionM)
      throw XrError(where + ".p[" + std::to_string(i) + "]: " + std::to_string(p[i]) +
                    " m is beyond " + std::to_string(static_cast<int>(kMaxTrackedPositionM)) +
                    " m of the tracking origin");
  const auto q = numbers<4>(j["q"], where + ".q");
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n < 0.5 || n > 1.5) throw XrError(where + ".q: not a unit quaternion");
  out.position = {p[0], p[1], p[2]};
  out.orientation = Eigen::Quaterniond(q[3] / n, q[0] / n, q[1] / n, q[2] / n);
  out.valid = true;
  return out;
}

// The head: an object with p and q, or null / absent (untracked).
XrPose head_pose(const json& msg) {
  const auto it = msg.find("head");
  if (it == msg.end() || it->is_null()) return {};
  if (!it->is_object()) throw XrError("head: expected an object or null");
  return pose_fields(*it, "head");
}

double optional_number(const json& j, const char* key, const std::string& where, double fallback) {
  const auto it = j.find(key);
  return it == j.end() ? fallback : number(*it, where + "." + key);
}

bool optional_bool(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) return false;
  if (!it->is_boolean()) throw XrError(where + "." + key + ": expected true or false");
  return it->get<bool>();
}

XrController controller(const json& msg, const char* side, const XrPose& head) {
  XrController c;
  const auto it = msg.find(side);
  if (it == msg.end() || it->is_null()) return c;
  const std::string where = side;
  if (!it->is_object()) throw XrError(where + ": expected an object or null");
  const json& j = *it;
  const XrPose world = pose_fields(j, where);
  if (world.valid && head.valid) {
    const Eigen::Isometry3d rel = head.isometry().inverse() * world.isometry();
    c.head_T_controller.position = rel.translation();
    c.head_T_controller.orientation = Eigen::Quaterniond(rel.rotation());
    c.head_T_controller.valid = true;
  }
  c.trigger = std::clamp(optional_number(j, "trigger", where, 0), 0.0, 1.0);
  c.grip = std::clamp(optional_number(j, "grip", where, 0), 0.0, 1.0);
  c.thumb = optional_bool(j, "thumb", where);
  if (j.contains("stick")) {
    const auto s = numbers<2>(j["stick"], where + ".stick");
    c.stick = {std::clamp(s[0], -1.0, 1.0), std::clamp(s[1], -1.0, 1.0)};
  }
  c.button_lower = optional_bool(j, "lower", where);
  c.button_upper = optional_bool(j, "upper", where);
  c.stick_click = optional_bool(j, "click", where);
  return c;
}

// Traces keep what tracking resolves: 1 µm, 1e-7 of a quaternion, 1e-4 of an axis.
double rounded(double v, double steps) { return std::round(v * steps) / steps; }

json pose_json(const XrPose& p) {
  if (!p.valid) return nullptr;
  const auto& q = p.orientation;
  auto m = [](double v) { return rounded(v, 1e6); };
  auto u = [](double v) { return rounded(v, 1e7); };
  return {{"p", {m(p.position.x()), m(p.position.y()), m(p.position.z())}},
          {"q", {u(q.x()), u(q.y()), u(q.z()), u(q.w())}}};
}

json controller_json(const XrController& c, const XrPose& head) {
  auto a = [](double v) { return rounded(v, 1e4); };
  json j = {{"trigger", a(c.trigger)}, {"grip", a(c.grip)},
            {"thumb", c.thumb},        {"stick", {a(c.stick.x()), a(c.stick.y())}},
            {"lower", c.button_lower}, {"upper", c.button_upper},
            {"click", c.stick_click}};
  if (c.head_T_controller.valid && head.valid) {
    const Eigen::Isometry3d world = head.isometry() * c.head_T_controller.isometry();
    XrPose w;
    w.position = world.translation();
    w.orientation = Eigen::Quaterniond(world.rotation());
    w.valid = true;
    const json p = pose_json(w);
    j["p"] = p["p"];
    j["q"] = p["q"];
  }
  return j;
}

}  // namespace

namespace {
json parse_object(std::string_view text) {
  json msg;
  try {
    msg = json::parse(text);
  } catch (const json::exception& e) {  // parse errors, and numbers out of range (1e999)
    throw XrError(std::string("not JSON: ") + e.what());
  }
  if (!msg.is_object()) throw XrError("expected a JSON object");
  return msg;
}

XrFrame frame_from(const json& msg, int64_t t_ns) {
  XrFrame f;
  f.t_ns = t_ns;
  if (const auto it = msg.find("t_ns"); it != msg.end()) {
    if (!it->is_number_integer()) throw XrError("t_ns: expected an integer [ns]");
    f.t_ns = it->get<int64_t>();
  }
  f.world_T_head = head_pose(msg);
  f.left = controller(msg, "left", f.world_T_head);
  f.right = controller(msg, "right", f.world_T_head);
  return f;
}
}  // namespace

XrFrame parse_xr_message(std::string_view text, int64_t t_ns) {
  return frame_from(parse_object(text), t_ns);
}

std::variant<XrFrame, XrControl> parse_page_message(std::string_view text, int64_t t_ns) {
  const json msg = parse_object(text);
  const auto type = msg.find("type");
  if (type == msg.end()) return frame_from(msg, t_ns);
  if (!type->is_string()) throw XrError("type: expected a string");
  XrControl c{type->get<std::string>(), ""};
  if (c.type == "view") {
    const auto cloud = msg.find("cloud");
    if (cloud == msg.end() || !cloud->is_string())
      throw XrError("cloud: expected \"full\", \"cropped\" or \"off\"");
    c.cloud = cloud->get<std::string>();
    if (c.cloud != "full" && c.cloud != "cropped" && c.cloud != "off")
      throw XrError("cloud: unknown view '" + c.cloud + "' (known: full, cropped, off)");
    return c;
  }
  if (c.type != "take_over")
    throw XrError("type: unknown control message '" + c.type + "' (known: take_over, view)");
  return c;
}

std::string format_xr_message(const XrFrame& f) {
  json j = {{"t_ns", f.t_ns},
            {"head", pose_json(f.world_T_head)},
            {"left", controller_json(f.left, f.world_T_head)},
            {"right", controller_json(f.right, f.world_T_head)}};
  return j.dump();
}

}  // namespace omnidp::xr
