#include "omnidp/validation/preview.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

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

namespace {
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

const char* const kArmJoints[7] = {"shoulder pitch", "shoulder roll", "shoulder yaw", "elbow",
                                   "wrist roll",     "wrist pitch",   "wrist yaw"};
}  // namespace

Image render_preview(const std::filesystem::path& episode, const PreviewOptions& o) {
  const dataset::EpisodeReader r(episode);
  const Font font(o.font);
  const int P = std::max(64, o.panel_px);
  const int top = font.ok() ? 40 : 0;  // the title bar
  Image img(2 * P, P + top);
  const Rgb ink{30, 30, 30}, grey{110, 110, 110};
  const int64_t n = r.num_frames();
  int64_t k = o.frame >= 0 ? o.frame : n / 2;
  if (n > 0) k = std::clamp<int64_t>(k, 0, n - 1);
  const auto& attrs = r.attributes();
  {
    std::string title = episode.filename().string() + "  |  " +
                        (attrs.task.empty() ? std::string("(no task)") : attrs.task) +
                        "  |  success " + std::to_string(attrs.success) + "  |  " +
                        std::to_string(n) + " frames";
    if (n >= 2)
      title += ", " + fmt("%.1f s", (r.frame_times().back() - r.frame_times().front()) * 1e-9);
    font.draw(img, 10, 27, title, 17, ink);
  }
  // Left: top view, ±crop radius, in the robot's axes (forward up, its left on the left): the G1's
  // MID-360 is mounted inverted, so the robot's left is the LiDAR's -y and up its -z.
  const double radius = attrs.crop_radius_m;
  const double scale = (P / 2.0 - 8) / radius;
  auto px = [&](double x, double y) {
    return std::pair<double, double>(P / 2.0 + y * scale, top + P / 2.0 - x * scale);
  };
  for (int a = 0; a < 360; ++a) {  // the crop circle
    const double t0 = a * M_PI / 180, t1 = (a + 1) * M_PI / 180;
    const auto [x0, y0] = px(radius * std::cos(t0), radius * std::sin(t0));
    const auto [x1, y1] = px(radius * std::cos(t1), radius * std::sin(t1));
    img.line(x0, y0, x1, y1, {180, 180, 180});
  }
  const double cx = P / 2.0, cy = top + P / 2.0;
  img.line(cx - 6, cy, cx + 6, cy, {0, 0, 0});
  img.line(cx, cy - 12, cx, cy + 6, {0, 0, 0});  // sensor, pointing forward
  float zmin = 0, zmax = 0;
  int64_t t_mark = 0;
  if (n > 0) {
    const dataset::Frame f = r.frame(k);
    t_mark = f.t_ns;
    zmin = 1e9f;
    zmax = -1e9f;
    for (size_t i = 2; i < f.xyz.size(); i += 3) {
      zmin = std::min(zmin, f.xyz[i]);
      zmax = std::max(zmax, f.xyz[i]);
    }
    const double span = std::max(1e-3f, zmax - zmin);
    // Draw low points first (the highest LiDAR z) so the top of objects stays visible.
    std::vector<size_t> order(f.xyz.size() / 3);
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return f.xyz[3 * a + 2] > f.xyz[3 * b + 2]; });
    for (size_t i : order) {
      const auto [x, y] = px(f.xyz[3 * i], f.xyz[3 * i + 1]);
      img.dot(x, y, 1, ramp((zmax - f.xyz[3 * i + 2]) / span));  // height: -z
    }
  }
  img.rect(0, top, P - 1, top + P - 1, {120, 120, 120});
  // The left panel's labels: what it shows, the axes, the scale, the colour legend.
  font.draw(img, 8, top + 18,
            "LiDAR frame " + std::to_string(k) + " from above (robot forward up, its left left)",
            13, ink);
  font.draw(img, cx + 4, top + 30, "forward (LiDAR x)", 12, grey);
  font.draw(img, 14, cy - 4, "left (LiDAR -y)", 12, grey);
  {
    const double bar = scale * 0.5;  // 0.5 m
    const int y = top + P - 14;
    img.line(12, y, 12 + bar, y, ink);
    img.line(12, y - 4, 12, y + 4, ink);
    img.line(12 + bar, y - 4, 12 + bar, y + 4, ink);
    font.draw(img, 16 + static_cast<int>(bar), y + 4, "0.5 m   crop " + fmt("%.2f m", radius), 12,
              ink);
    // Colour: the point's height relative to the LiDAR (its -z).
    const int lx = P - 30, ly0 = top + 40, ly1 = top + 160;
    for (int yy = ly0; yy <= ly1; ++yy)
      for (int xx = lx; xx < lx + 12; ++xx)
        img.set(xx, yy, ramp(1.0 - double(yy - ly0) / (ly1 - ly0)));
    font.draw(img, lx - 92, ly0 + 5, fmt("%+.2f m height", -zmin), 11, ink);
    font.draw(img, lx - 92, ly1 + 4, fmt("%+.2f m", -zmax), 11, ink);
  }

  // Right: arm joints 15..28 over time; targets (action) light, measured (qpos) solid.
  const int x0 = P + 46, x1 = 2 * P - 10, y0 = top + 26, y1 = top + P - 96;
  img.rect(P, top, 2 * P - 1, top + P - 1, {120, 120, 120});
  font.draw(img, P + 8, top + 18, "arm joints [rad]: qpos solid, action (target) light", 13, ink);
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
    const double T = std::max<int64_t>(1, t.back() - t.front()) * 1e-9;
    auto X = [&](int64_t ti) {
      return x0 + (x1 - x0) * static_cast<double>(ti - t.front()) /
                      std::max<int64_t>(1, t.back() - t.front());
    };
    auto Y = [&](double v) { return y1 - (y1 - y0) * (v - lo) / vspan; };
    if (lo < 0 && hi > 0) img.line(x0, Y(0), x1, Y(0), {200, 200, 200});
    img.line(x0, y0, x0, y1, grey);
    img.line(x0, y1, x1, y1, grey);
    for (double v : {lo, hi})
      font.draw(img, P + 4, static_cast<int>(Y(v)) + 4, fmt("%.2f", v), 11, ink);
    if (lo < 0 && hi > 0) font.draw(img, P + 4, static_cast<int>(Y(0)) + 4, "0", 11, ink);
    for (double f : {0.0, 0.5, 1.0}) {
      const double xx = x0 + (x1 - x0) * f;
      img.line(xx, y1, xx, y1 + 4, grey);
      font.draw(img, static_cast<int>(xx) - 12, y1 + 17, fmt("%.1f s", f * T), 11, ink);
    }
    for (bool light : {true, false})
      for (int j = 15; j < 29; ++j)
        for (int64_t i = 1; i < n; ++i) {
          const double a0 = light ? act[(i - 1) * 28 + j - 15] : q[(i - 1) * 43 + j];
          const double a1 = light ? act[i * 28 + j - 15] : q[i * 43 + j];
          img.line(X(t[i - 1]), Y(a0), X(t[i]), Y(a1), joint_colour(j - 15, light));
        }
    img.line(X(t_mark), y0, X(t_mark), y1, {0, 0, 0});
    font.draw(img, static_cast<int>(X(t_mark)) + 3, y0 + 10, "frame " + std::to_string(k), 11, ink);
  }
  // The legend: one colour per joint of an arm, the same for the left (15..21) and right (22..28).
  const int ly = top + P - 58;
  font.draw(img, P + 8, ly, "each colour: that joint of the left and of the right arm", 12, grey);
  for (int j = 0; j < 7; ++j) {
    const int lx = P + 8 + (j % 4) * (P / 4), yy = ly + 18 + (j / 4) * 18;
    for (int d = 0; d < 16; ++d) img.line(lx + d, yy - 4, lx + d, yy - 2, joint_colour(j, false));
    font.draw(img, lx + 20, yy, kArmJoints[j], 12, ink);
  }
  return img;
}

}  // namespace omnidp::validation
