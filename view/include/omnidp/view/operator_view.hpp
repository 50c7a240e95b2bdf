#pragma once
// The operator's view: what the headset page draws, fed from a teleop session and the LiDAR
// input, published to a ViewSink (the WebXR server) by a thread of its own. The control loop only
// hands over its step (a copy under a lock); the LiDAR thread only swaps a buffer. Clouds go out
// as they come (10 Hz), the robot at robot_rate_hz, the HUD at hud_rate_hz.

#include <cstdint>
#include <memory>
#include <mutex>
#include <span>

#include "omnidp/lidar/prepare_frame.hpp"
#include "omnidp/session/teleop_session.hpp"
#include "omnidp/view/view_messages.hpp"
#include "omnidp/xr/webxr_server.hpp"

namespace omnidp::view {

struct OperatorViewOptions {
  double robot_rate_hz = 30;             // wrists, targets, the LiDAR's pose
  double hud_rate_hz = 4;                // recording and link state
  size_t max_full_points = 30000;        // a longer scan is thinned (every k-th point)
  lidar::PrepareOptions prepare;         // the cropped view: the recorder's crop and point count
  uint64_t seed = 1;                     // its downsampling (not the episode's draw)
  int64_t lidar_stale_ns = 300'000'000;  // no cloud for this long: the LiDAR is stale
  void validate() const;
};

struct OperatorViewStats {
  uint64_t clouds_in = 0;       // clouds pushed
  uint64_t clouds_skipped = 0;  // replaced by a newer one before the view thread took them
  uint64_t clouds_out = 0;      // cloud messages published (full and cropped)
  uint64_t robot_out = 0, hud_out = 0;
  double encode_ms_mean = 0;  // preparing and encoding one cloud's messages [ms]
  double thread_cpu_s = 0;    // the view thread's CPU time so far [s]
};

class OperatorView {
 public:
  /// Registers with `session` (on_control) and starts the thread; `session` and `sink` must
  /// outlive it. Throws std::invalid_argument for bad options.
  OperatorView(session::TeleopSession& session, xr::ViewSink& sink,
               const OperatorViewOptions& options = {});
  ~OperatorView();  // unregisters, then joins the thread
  OperatorView(const OperatorView&) = delete;
  OperatorView& operator=(const OperatorView&) = delete;

  /// A raw LiDAR cloud (xyz [m] interleaved, LiDAR frame, stamped `t_ns` [host ns]); any
  /// thread, returns at once: only the newest waits for the view thread.
  void push_cloud(int64_t t_ns, std::span<const float> xyz);
  OperatorViewStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Hands clouds from an input made before the view (the recorder's) to the view while one is
/// attached; any thread. Clouds with no view attached are dropped.
class CloudRelay {
 public:
  class Attachment {
   public:
    explicit Attachment(CloudRelay& relay) : relay_(relay) {}
    ~Attachment();  // detaches: no push reaches the view after it
    Attachment(const Attachment&) = delete;
    Attachment& operator=(const Attachment&) = delete;

   private:
    CloudRelay& relay_;
  };
  /// Attaches `view` until the returned object is destroyed (before the view).
  [[nodiscard]] std::unique_ptr<Attachment> attach(OperatorView& view);
  void push(int64_t t_ns, std::span<const float> xyz);

 private:
  std::mutex mutex_;  // held across a push: detaching waits for one in progress
  OperatorView* view_ = nullptr;
};

/// The HUD from the session's status and what the view measured itself (pure).
///   lidar_hz: clouds in the last second (nullopt: none ever); lidar_stale: none recently;
///   ik_share: engaged steps whose IK reached its target, last ~10 s (nullopt: none engaged).
HudState make_hud(const session::SessionStatus& status, const robot::Staleness& staleness,
                  std::optional<double> lidar_hz, bool lidar_stale, std::optional<double> ik_share);

}  // namespace omnidp::view
