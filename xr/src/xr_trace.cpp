#include "omnidp/xr/xr_trace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/xr/xr_message.hpp"

namespace omnidp::xr {

XrTrace parse_xr_trace(std::string_view text, const std::string& source) {
  XrTrace trace;
  size_t line_no = 0, pos = 0;
  bool header = false;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    const std::string where = source + ":" + std::to_string(line_no);
    if (!header) {
      nlohmann::json h = nlohmann::json::parse(line, nullptr, false);
      if (!h.is_object() || !h.contains(kTraceHeaderKey))
        throw XrError(where +
                      ": not an omnidp XR trace (the first line must be {\"omnidp_xr_trace\": 1})");
      if (h[kTraceHeaderKey] != 1)
        throw XrError(where + ": trace version " + h[kTraceHeaderKey].dump() +
                      " is not supported (1 is)");
      header = true;
      continue;
    }
    xr::XrFrame f;
    try {
      f = parse_xr_message(line, INT64_MIN);
    } catch (const XrError& e) {
      throw XrError(where + ": " + e.what());
    }
    if (f.t_ns == INT64_MIN) throw XrError(where + ": t_ns is missing");
    if (!trace.frames.empty() && f.t_ns < trace.frames.back().t_ns)
      throw XrError(where + ": t_ns goes backwards");
    trace.frames.push_back(f);
  }
  if (!header) throw XrError(source + ": empty file, not an omnidp XR trace");
  return trace;
}

XrTrace read_xr_trace(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw XrError(path.string() + ": cannot open the XR trace");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_xr_trace(ss.str(), path.string());
}

XrTraceWriter::XrTraceWriter(const std::filesystem::path& path) : path_(path) {
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw XrError(path.string() + ": cannot create the XR trace");
  out_ << "{\"" << kTraceHeaderKey << "\": 1}\n" << std::flush;
}

void XrTraceWriter::append(const xr::XrFrame& frame) {
  out_ << format_xr_message(frame) << '\n' << std::flush;
  if (!out_) throw XrError(path_.string() + ": write failed (disk full?)");
  ++frames_;
}

XrTracePlayer::XrTracePlayer(XrTrace trace, int64_t start_ns, int plays, int64_t pause_ns)
    : trace_(std::move(trace)),
      plays_(std::max(1, plays)),
      pause_ns_(std::max<int64_t>(0, pause_ns)) {
  restart(start_ns);
}

void XrTracePlayer::restart(int64_t start_ns) {
  start_ns_ = first_start_ns_ = start_ns;
  play_ = 0;
  next_ = 0;
}

std::optional<xr::XrFrame> XrTracePlayer::latest(int64_t now_ns) {
  if (trace_.frames.empty()) return std::nullopt;
  const int64_t period = trace_.duration_ns() + pause_ns_;
  while (play_ + 1 < plays_ && now_ns - start_ns_ >= period) {
    start_ns_ += period;
    ++play_;
    next_ = 0;
  }
  if (now_ns - start_ns_ > trace_.duration_ns() && play_ + 1 < plays_)
    return std::nullopt;  // pause
  const int64_t t0 = trace_.frames.front().t_ns;
  while (next_ < trace_.frames.size() && trace_.frames[next_].t_ns - t0 <= now_ns - start_ns_)
    ++next_;
  if (next_ == 0) return std::nullopt;
  xr::XrFrame f = trace_.frames[next_ - 1];
  f.t_ns = start_ns_ + (f.t_ns - t0);
  return f;
}

bool XrSource::wait_for_frame(int64_t, int64_t deadline_mono_ns) {
  sleep_until_monotonic(deadline_mono_ns);
  return false;
}

bool XrTracePlayer::wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns) {
  for (;;) {
    const int64_t now = host_time_ns();
    const auto f = latest(now);
    if (f && f->t_ns > after_t_ns) return true;
    const int64_t left = deadline_mono_ns - monotonic_ns();
    if (left <= 0 || trace_.frames.empty()) return false;
    // When the next frame is due on the host clock: the next one of this play, else the next
    // play's first; none after the last play.
    const int64_t t0 = trace_.frames.front().t_ns;
    // (In a pause, none is current until the next play: its first frame is the next.)
    int64_t due = INT64_MAX;
    if (next_ < trace_.frames.size() && now - start_ns_ <= trace_.duration_ns())
      due = start_ns_ + (trace_.frames[next_].t_ns - t0);
    else if (play_ + 1 < plays_)
      due = start_ns_ + trace_.duration_ns() + pause_ns_;
    const int64_t wait = std::min(left, due == INT64_MAX ? left : std::max<int64_t>(0, due - now));
    sleep_for_ns(wait);
  }
}

bool XrTracePlayer::finished(int64_t now_ns) const {
  const int64_t period = trace_.duration_ns() + pause_ns_;
  return now_ns - first_start_ns_ > (plays_ - 1) * period + trace_.duration_ns();
}

namespace detail {
extern const std::string_view kPickAndPlaceTrace;
}

XrTrace bundled_trace(std::string_view name) {
  if (name == "pick-and-place")
    return parse_xr_trace(detail::kPickAndPlaceTrace, "pick_and_place.xrtrace");
  throw XrError("no bundled XR trace named '" + std::string(name) + "' (there is: pick-and-place)");
}

XrTrace load_xr_trace(const std::string& name_or_path) {
  if (name_or_path == "pick-and-place") return bundled_trace(name_or_path);
  return read_xr_trace(name_or_path);
}

namespace {
double smooth(double x) {  // 0..1 -> 0..1 with zero slope at both ends
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
}  // namespace

XrTrace synthetic_pick_and_place_trace(int64_t start_ns, double rate_hz) {
  // Key poses of the right controller relative to its engage pose, OpenXR axes (x right, y up,
  // z back) [m], and the hand closure, at times [s].
  struct Key {
    double t, x, y, z, close;
  };
  const Key keys[] = {
      {1.0, 0.00, 0.00, 0.00, 0.0},     // engaged
      {2.5, 0.00, -0.08, -0.03, 0.0},   // reach down and forward to the object
      {3.2, 0.00, -0.08, -0.03, 1.0},   // grasp
      {4.2, 0.00, 0.00, -0.03, 1.0},    // lift
      {5.4, -0.15, 0.00, -0.03, 1.0},   // carry to the left
      {6.4, -0.15, -0.08, -0.03, 1.0},  // lower
      {7.0, -0.15, -0.08, -0.03, 0.0},  // release
      {8.2, 0.00, 0.00, 0.00, 0.0},     // back
  };
  const double duration_s = 9.5;
  XrTrace trace;
  const int n = static_cast<int>(duration_s * rate_hz);
  for (int k = 0; k <= n; ++k) {
    const double t = k / rate_hz;
    xr::XrFrame f;
    f.t_ns = start_ns + static_cast<int64_t>(std::llround(t * 1e9));
    f.world_T_head.valid = true;
    f.world_T_head.position = {0.0, 1.55, 0.0};
    f.world_T_head.orientation =  // a little head sway, as a person has
        Eigen::Quaterniond(Eigen::AngleAxisd(0.03 * std::sin(0.7 * t), Eigen::Vector3d::UnitY()));
    // The left controller rests, the right one does the task.
    f.left.head_T_controller.valid = true;
    f.left.head_T_controller.position = {-0.20, -0.35, -0.25};
    Key a = keys[0], b = keys[0];
    for (size_t i = 0; i + 1 < std::size(keys); ++i)
      if (t >= keys[i].t) {
        a = keys[i];
        b = keys[i + 1];
      }
    if (t >= keys[std::size(keys) - 1].t) a = b = keys[std::size(keys) - 1];
    const double s = b.t > a.t ? smooth((t - a.t) / (b.t - a.t)) : 1.0;
    const Eigen::Vector3d offset(a.x + s * (b.x - a.x), a.y + s * (b.y - a.y),
                                 a.z + s * (b.z - a.z));
    f.right.head_T_controller.valid = true;
    f.right.head_T_controller.position = Eigen::Vector3d(0.20, -0.30, -0.30) + offset;
    f.right.trigger = a.close + s * (b.close - a.close);
    f.right.grip = t >= 0.8 && t <= 8.6 ? 1.0 : 0.0;
    f.left.button_lower = (t >= 0.3 && t < 0.45) || (t >= 9.0 && t < 9.15);  // X: start, save
    trace.frames.push_back(f);
  }
  return trace;
}

}  // namespace omnidp::xr
