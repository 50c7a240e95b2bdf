#pragma once
// The XR message: what the WebXR page sends each frame and what a trace file stores per line
// (JSON, docs/teleop.md "XR messages"). Pure, no I/O.

#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include "omnidp/xr/xr_types.hpp"

namespace omnidp::xr {

/// A malformed message; what() names the field.
class XrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses one message. Poses in it are XR-world poses (OpenXR axes, quaternion x, y, z, w as
/// WebXR gives them); controllers are re-expressed relative to the head. A missing or null
/// "head"/"left"/"right" is an untracked pose. `t_ns` is the receipt time stamped on the frame
/// unless the message has its own "t_ns". Throws XrError naming the bad field.
xr::XrFrame parse_xr_message(std::string_view json, int64_t t_ns);

/// A control message from the page (docs/teleop.md):
///   {"type": "take_over"}: this page takes the robot over from the page that drives it;
///   {"type": "view", "cloud": "full" | "cropped" | "off"}: which LiDAR cloud this page wants
///   streamed ("What the headset shows").
struct XrControl {
  std::string type;
  std::string cloud;  // "view" only: full, cropped or off
};

/// What the WebXR page sends: an XR frame (as parse_xr_message), or a control message when the
/// object has a "type". Throws XrError naming the bad field or the unknown type.
std::variant<xr::XrFrame, XrControl> parse_page_message(std::string_view json, int64_t t_ns);

/// The message for a frame, with its "t_ns" (one trace line, no newline).
std::string format_xr_message(const xr::XrFrame& frame);

}  // namespace omnidp::xr
