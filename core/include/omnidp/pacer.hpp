#pragma once
// A fixed-rate loop on CLOCK_MONOTONIC (std::chrono::steady_clock), the one pacer of every
// real-time loop (teleop session, replay, run-policy through replay).

#include <chrono>
#include <cstdint>

namespace omnidp {

/// Ticks every 1 / rate_hz from construction. wait() sleeps until the next tick. When the tick
/// has already passed (the step took longer than the period) it is an overrun: wait() returns
/// at once and the schedule restarts from now, so a slow step is never followed by a burst of
/// late steps catching up.
class FixedRatePacer {
 public:
  /// Throws std::invalid_argument unless rate_hz is finite and > 0.
  explicit FixedRatePacer(double rate_hz);
  /// Sleeps until the next tick. Returns false, without sleeping, on an overrun.
  bool wait();
  uint64_t overruns() const { return overruns_; }
  std::chrono::nanoseconds period() const { return period_; }

 private:
  std::chrono::nanoseconds period_;
  std::chrono::steady_clock::time_point next_;
  uint64_t overruns_ = 0;
};

}  // namespace omnidp
