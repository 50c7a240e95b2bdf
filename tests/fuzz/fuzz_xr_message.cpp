// The XR message a page sends over the WebSocket (xr/xr_message.hpp).
#include <cmath>

#include "fuzz_support.hpp"
#include "omnidp/xr/xr_message.hpp"

namespace {
void check_pose(const omnidp::xr::XrPose& p) {
  if (!p.valid) return;
  FUZZ_CHECK(p.position.allFinite(), "a parsed pose has a non-finite position");
  FUZZ_CHECK(p.orientation.coeffs().allFinite(), "a parsed pose has a non-finite orientation");
  FUZZ_CHECK(std::abs(p.orientation.norm() - 1.0) < 1e-6,
             "a parsed orientation is not a unit quaternion");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  try {
    const auto msg = xr::parse_page_message(fuzz::as_text(data, size), 0);
    if (const auto* f = std::get_if<xr::XrFrame>(&msg)) {
      check_pose(f->world_T_head);
      for (const auto* c : {&f->left, &f->right}) {
        check_pose(c->head_T_controller);
        FUZZ_CHECK(c->trigger >= 0 && c->trigger <= 1 && c->grip >= 0 && c->grip <= 1,
                   "trigger/grip outside [0, 1]");
        FUZZ_CHECK(c->stick.allFinite() && c->stick.cwiseAbs().maxCoeff() <= 1,
                   "stick outside [-1, 1]");
      }
      // What the server parsed, it can write back as a trace line and read again.
      const auto again = xr::parse_xr_message(xr::format_xr_message(*f), 0);
      FUZZ_CHECK(again.left.head_T_controller.valid == f->left.head_T_controller.valid,
                 "format/parse lost a pose");
    } else {
      const auto& c = std::get<xr::XrControl>(msg);
      FUZZ_CHECK(
          c.type == "take_over" ||
              (c.type == "view" && (c.cloud == "full" || c.cloud == "cropped" || c.cloud == "off")),
          "an unknown control message or view was accepted");
    }
  } catch (const xr::XrError&) {
  }
  return 0;
}
