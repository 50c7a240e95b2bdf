#pragma once
// LowState_.tick (the robot's own clock, 1 ms per count, uint32 wrapping) mapped onto the host
// clock by the min-delay rule (as lidar::ClockMapper does for the MID-360): the host receipt
// minus the tick is smallest for the least-delayed sample, and delay only adds. A busy host
// delays receipt by tens of ms; the tick says when the robot sent. Pure, no I/O.

#include <cstdint>
#include <deque>
#include <utility>

namespace omnidp::robot {

struct TickClockOptions {
  int64_t window_ns = 10'000'000'000;  // the minimum is taken over this much recent receipt time
  int64_t max_lag_ns = 1'000'000'000;  // a mapped stamp this far behind receipt means the tick
                                       // does not run at the host's rate: start over
  int64_t recent_ns = 1'000'000'000;   // when the smallest offset of this last stretch exceeds the
  int64_t drift_ns = 5'000'000;        // window's by drift_ns, the tick runs slow (a simulator
                                       // below real time): the stretch's minimum is used
};

class TickClock {
 public:
  explicit TickClock(const TickClockOptions& options = {}) : options_(options) {}
  /// The host time [ns] the robot sent a sample with `tick` that arrived at `receive_ns`:
  /// tick·1 ms + the smallest offset seen in the window, never after the receipt, never before
  /// the previous stamp. The receipt itself while the tick does not advance (a simulator that
  /// leaves it 0) or right after it jumped back (a reboot).
  int64_t stamp(uint32_t tick, int64_t receive_ns);
  bool mapped() const { return mapped_; }  // the last stamp came from the tick
  uint64_t resets() const { return resets_; }
  uint64_t drifting() const { return drifting_; }  // stamps mapped with the short stretch

 private:
  void reset(uint32_t tick);
  TickClockOptions options_;
  bool started_ = false, mapped_ = false;
  uint32_t last_tick_ = 0;
  int64_t tick_ms_ = 0;  // unwrapped
  int64_t last_stamp_ = INT64_MIN;
  std::deque<std::pair<int64_t, int64_t>>
      recent_;  // (receive_ns, receive − tick), increasing offsets
  uint64_t drifting_ = 0;
  uint64_t resets_ = 0;
};

}  // namespace omnidp::robot
