#include "omnidp/converters/cloud_image.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace omnidp::converters {

void CloudImageOptions::validate() const {
  if (kind == CloudImageKind::kNone) throw std::invalid_argument("cloud image: no kind chosen");
  if (size_px < 8 || size_px > 1024) throw std::invalid_argument("--image-size must be 8..1024");
  if (!(range_m > 0) || !std::isfinite(range_m))
    throw std::invalid_argument("cloud image: range must be > 0 m");
}

void render_cloud_image(std::span<const float> xyz, const CloudImageOptions& o,
                        std::span<uint8_t> rgb) {
  o.validate();
  const int n = o.size_px;
  if (rgb.size() != static_cast<size_t>(n) * n * 3)
    throw std::invalid_argument("cloud image: the output holds " + std::to_string(rgb.size()) +
                                " bytes, not " + std::to_string(n * n * 3));
  std::fill(rgb.begin(), rgb.end(), uint8_t{0});
  const double r = o.range_m, half = n / 2.0;
  const double focal = half / std::tan(60.0 * M_PI / 180.0);  // 120° field of view
  auto grey = [](double t) {                                  // t in [0, 1] -> 1..255
    return static_cast<uint8_t>(1 + std::lround(254 * std::clamp(t, 0.0, 1.0)));
  };
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const double fwd = xyz[i], left = -static_cast<double>(xyz[i + 1]),
                 up = -static_cast<double>(xyz[i + 2]);
    if (!std::isfinite(fwd) || !std::isfinite(left) || !std::isfinite(up)) continue;
    const double dist = std::sqrt(fwd * fwd + left * left + up * up);
    if (dist > r) continue;
    double u, v, t;
    if (o.kind == CloudImageKind::kEgoDepth) {
      if (fwd <= 1e-3) continue;
      u = half - focal * left / fwd;
      v = half - focal * up / fwd;
      t = 1 - dist / r;
    } else {
      u = half - left / r * half;
      v = half - fwd / r * half;
      t = (up + r) / (2 * r);
    }
    const int col = static_cast<int>(std::floor(u)), row = static_cast<int>(std::floor(v));
    if (col < 0 || col >= n || row < 0 || row >= n) continue;
    uint8_t* px = &rgb[(static_cast<size_t>(row) * n + col) * 3];
    const uint8_t g = grey(t);
    if (g > px[0]) px[0] = px[1] = px[2] = g;  // nearest (ego) or highest (top) wins
  }
}

CloudImageKind parse_cloud_image_kind(const std::string& text) {
  if (text == "ego-depth") return CloudImageKind::kEgoDepth;
  if (text == "top") return CloudImageKind::kTop;
  if (text == "none" || text.empty()) return CloudImageKind::kNone;
  throw std::invalid_argument("--image must be ego-depth, top or none (got '" + text + "')");
}

std::string to_text(CloudImageKind kind) {
  switch (kind) {
    case CloudImageKind::kEgoDepth:
      return "ego-depth";
    case CloudImageKind::kTop:
      return "top";
    case CloudImageKind::kNone:
      break;
  }
  return "none";
}

}  // namespace omnidp::converters
