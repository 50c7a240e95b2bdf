#pragma once
// XR traces: a recorded XR session, one message per line (JSON Lines), first line a header.
// Saved by `omnidp teleop --save-xr-trace`, replayed by `--xr-trace` (tests and the demo too).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omnidp/xr/xr_types.hpp"

namespace omnidp::xr {

inline constexpr std::string_view kTraceHeaderKey = "omnidp_xr_trace";  // {"omnidp_xr_trace": 1}

struct XrTrace {
  std::vector<xr::XrFrame> frames;  // t_ns never decreasing
  int64_t duration_ns() const {
    return frames.empty() ? 0 : frames.back().t_ns - frames.front().t_ns;
  }
};

/// Parses trace text; `source` names it in errors ("file:line: field: problem"). Throws XrError.
XrTrace parse_xr_trace(std::string_view text, const std::string& source);
/// Reads a trace file. Throws XrError naming the file and line.
XrTrace read_xr_trace(const std::filesystem::path& path);

/// Appends frames to a trace file as they come (flushed every line: a crash keeps the session).
class XrTraceWriter {
 public:
  /// Creates or truncates the file. Throws XrError if it cannot.
  explicit XrTraceWriter(const std::filesystem::path& path);
  void append(const xr::XrFrame& frame);
  uint64_t frames() const { return frames_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  uint64_t frames_ = 0;
};

/// Something that delivers the latest XR frame: the WebXR server or a trace being replayed.
class XrSource {
 public:
  virtual ~XrSource() = default;
  /// The newest frame at `now_ns` (host clock), or nullopt before the first one.
  virtual std::optional<xr::XrFrame> latest(int64_t now_ns) = 0;
  /// True when no more frames will come (a trace played to its end).
  virtual bool finished(int64_t now_ns) const = 0;
  /// Called once by the session when its control loop starts (the robot is heard). A trace
  /// replays from then on, so start-up time never eats its first seconds; live sources ignore it.
  virtual void start(int64_t now_ns) { (void)now_ns; }
  /// Blocks until latest() has a frame received after `after_t_ns` (host clock), or until
  /// `deadline_mono_ns` (monotonic_ns()) passes. True: such a frame is there. The session's
  /// control step runs as a frame arrives, not at the next tick. This default cannot tell when
  /// frames come: it sleeps to the deadline and returns false (the step that follows is the
  /// clock's, whether or not a frame came meanwhile).
  virtual bool wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns);
};

/// Replays a trace in real time from `start_ns`, frames re-stamped onto the host clock;
/// `plays` times in a row, `pause_ns` apart (nothing is delivered in the pause).
class XrTracePlayer final : public XrSource {
 public:
  XrTracePlayer(XrTrace trace, int64_t start_ns, int plays = 1, int64_t pause_ns = 1'000'000'000);
  std::optional<xr::XrFrame> latest(int64_t now_ns) override;
  bool finished(int64_t now_ns) const override;
  /// Restarts the replay at `now_ns`.
  void start(int64_t now_ns) override { restart(now_ns); }
  /// Sleeps until the trace's next frame is due (or the deadline): frames come when they are due.
  bool wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns) override;
  /// Restarts the replay at `start_ns`, all plays again.
  void restart(int64_t start_ns);
  const XrTrace& trace() const { return trace_; }
  /// Which play is running at the last latest() call (0-based).
  int play() const { return play_; }

 private:
  XrTrace trace_;
  int plays_ = 1;
  int64_t pause_ns_ = 0;
  int64_t start_ns_ = 0, first_start_ns_ = 0;
  int play_ = 0;
  size_t next_ = 0;
};

/// Traces compiled into omnidp, by name ("pick-and-place": xr/traces/pick_and_place.xrtrace,
/// made by synthetic_pick_and_place_trace(0)). Throws XrError listing the names for others.
XrTrace bundled_trace(std::string_view name);
/// A trace argument: a bundled trace's name or a file path.
XrTrace load_xr_trace(const std::string& name_or_path);

/// A scripted pick-and-place reach, as an operator would do it in the simulator's table scene:
/// X (start episode), right grip engaged, reach down and forward to the object, close the hand,
/// lift, carry 15 cm to the left, lower, open, come back, release, X (save). 72 Hz.
XrTrace synthetic_pick_and_place_trace(int64_t start_ns = 0, double rate_hz = 72.0);

}  // namespace omnidp::xr
