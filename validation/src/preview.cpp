#include "omnidp/validation/preview.hpp"

#include <algorithm>
#include <cmath>

#include "omnidp/dataset/episode_reader.hpp"

namespace omnidp::validation {

namespace {
// Height colour ramp: blue (low) -> green -> red (high).
Rgb ramp(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(2 * t - 0.5, 0.0, 1.0), g = 1 - std::abs(2 * t - 1),
               b = std::clamp(1.5 - 2 * t, 0.0, 1.0);
  return {static_cast<uint8_t>(40 + 200 * r), static_cast<uint8_t>(40 + 180 * g),
          static_cast<uint8_t>(40 + 200 * b)};
}

Rgb joint_colour(int j, bool light) {
  static const Rgb palette[7] = {{31, 119, 180},  {255, 127, 14}, {44, 160, 44},  {214, 39, 40},
                                 {148, 103, 189}, {140, 86, 75},  {227, 119, 194}};
  Rgb c = palette[j % 7];
  if (light)
    c = {static_cast<uint8_t>((c.r + 2 * 255) / 3), static_cast<uint8_t>((c.g + 2 * 255) / 3),
         static_cast<uint8_t>((c.b + 2 * 255) / 3)};
  return c;
}
}  // namespace

Image render_preview(const std::filesystem::path& episode, const PreviewOptions& o) {
  const dataset::EpisodeReader r(episode);
  const int P = std::max(64, o.panel_px);
  Image img(2 * P, P);
  const int64_t n = r.num_frames();
  // Left: top view (x forward = up, y left = left), ±crop radius.
  const double radius = r.attributes().crop_radius_m;
  const double scale = (P / 2.0 - 8) / radius;
  auto px = [&](double x, double y) {
    return std::pair<double, double>(P / 2.0 - y * scale, P / 2.0 - x * scale);
  };
  for (int a = 0; a < 360; ++a) {  // the crop circle
    const double t0 = a * M_PI / 180, t1 = (a + 1) * M_PI / 180;
    const auto [x0, y0] = px(radius * std::cos(t0), radius * std::sin(t0));
    const auto [x1, y1] = px(radius * std::cos(t1), radius * std::sin(t1));
    img.line(x0, y0, x1, y1, {180, 180, 180});
  }
  img.line(P / 2.0 - 6, P / 2.0, P / 2.0 + 6, P / 2.0, {0, 0, 0});
  img.line(P / 2.0, P / 2.0 - 12, P / 2.0, P / 2.0 + 6, {0, 0, 0});  // sensor, pointing forward
  int64_t k = o.frame >= 0 ? o.frame : n / 2;
  int64_t t_mark = 0;
  if (n > 0) {
    k = std::clamp<int64_t>(k, 0, n - 1);
    const dataset::Frame f = r.frame(k);
    t_mark = f.t_ns;
    float zmin = 1e9f, zmax = -1e9f;
    for (size_t i = 2; i < f.xyz.size(); i += 3) {
      zmin = std::min(zmin, f.xyz[i]);
      zmax = std::max(zmax, f.xyz[i]);
    }
    const double span = std::max(1e-3f, zmax - zmin);
    // Draw low points first so the top of objects stays visible.
    std::vector<size_t> order(f.xyz.size() / 3);
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return f.xyz[3 * a + 2] < f.xyz[3 * b + 2]; });
    for (size_t i : order) {
      const auto [x, y] = px(f.xyz[3 * i], f.xyz[3 * i + 1]);
      img.dot(x, y, 1, ramp((f.xyz[3 * i + 2] - zmin) / span));
    }
  }
  img.rect(0, 0, P - 1, P - 1, {120, 120, 120});

  // Right: arm joints 15..28 over time; targets (action) light, measured (qpos) solid.
  const int x0 = P + 10, x1 = 2 * P - 10, y0 = 10, y1 = P - 10;
  img.rect(P, 0, 2 * P - 1, P - 1, {120, 120, 120});
  if (n >= 2) {
    const auto& t = r.frame_times();
    const auto q = r.read_doubles(dataset::path::kQpos, 0, n);
    const auto act = r.read_doubles(dataset::path::kAction, 0, n);
    double lo = 1e9, hi = -1e9;
    for (int64_t i = 0; i < n; ++i)
      for (int j = 15; j < 29; ++j) {
        lo = std::min({lo, q[i * 43 + j], act[i * 28 + j - 15]});
        hi = std::max({hi, q[i * 43 + j], act[i * 28 + j - 15]});
      }
    const double vspan = std::max(1e-3, hi - lo);
    auto X = [&](int64_t ti) {
      return x0 + (x1 - x0) * static_cast<double>(ti - t.front()) /
                      std::max<int64_t>(1, t.back() - t.front());
    };
    auto Y = [&](double v) { return y1 - (y1 - y0) * (v - lo) / vspan; };
    if (lo < 0 && hi > 0) img.line(x0, Y(0), x1, Y(0), {200, 200, 200});
    for (bool light : {true, false})
      for (int j = 15; j < 29; ++j)
        for (int64_t i = 1; i < n; ++i) {
          const double a0 = light ? act[(i - 1) * 28 + j - 15] : q[(i - 1) * 43 + j];
          const double a1 = light ? act[i * 28 + j - 15] : q[i * 43 + j];
          img.line(X(t[i - 1]), Y(a0), X(t[i]), Y(a1), joint_colour(j - 15, light));
        }
    img.line(X(t_mark), y0, X(t_mark), y1, {0, 0, 0});
  }
  return img;
}

}  // namespace omnidp::validation
