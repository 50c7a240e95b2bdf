// The operator view's cloud messages: any floats encode to a message that decodes to the valid
// points (every k-th of them), each within half a unit of the input, none clipped; any bytes
// decode to a cloud or a ViewError.
#include <cmath>
#include <cstring>
#include <vector>

#include "fuzz_support.hpp"
#include "omnidp/view/view_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  try {
    view::decode_cloud({data, size});
  } catch (const view::ViewError&) {
  }
  if (size < 1) return 0;
  const size_t max_points = 1 + data[0] % 64;
  std::vector<float> xyz((size - 1) / 12 * 3);
  if (!xyz.empty()) std::memcpy(xyz.data(), data + 1, xyz.size() * sizeof(float));
  std::vector<float> valid;
  for (size_t i = 0; i < xyz.size(); i += 3) {
    const float* p = &xyz[i];
    // A return: finite, not (0, 0, 0), within 1 km (the encoder leaves the rest out).
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    const bool near =
        finite && std::fabs(p[0]) <= 1000 && std::fabs(p[1]) <= 1000 && std::fabs(p[2]) <= 1000;
    if (near && (p[0] != 0 || p[1] != 0 || p[2] != 0)) valid.insert(valid.end(), p, p + 3);
  }
  std::string msg;
  view::encode_cloud(view::CloudKind::kFull, 7, xyz, max_points, NAN, msg);
  const auto back = view::decode_cloud({reinterpret_cast<const uint8_t*>(msg.data()), msg.size()});
  const size_t n = valid.size() / 3;
  const size_t stride = n > max_points ? (n + max_points - 1) / max_points : 1;
  FUZZ_CHECK(back.xyz.size() / 3 == (n + stride - 1) / stride, "wrong number of points kept");
  FUZZ_CHECK(back.xyz.size() / 3 <= max_points, "more points than max_points");
  FUZZ_CHECK(back.raw_points == xyz.size() / 3, "raw_points is not the input's count");
  for (size_t k = 0; k < back.xyz.size(); ++k) {
    const float want = valid[(k / 3) * stride * 3 + k % 3];
    const double tol = back.scale_m * 0.5 + std::fabs(want) * 1e-6;
    FUZZ_CHECK(std::fabs(back.xyz[k] - want) <= tol, "a point moved by more than half a unit");
  }
  return 0;
}
