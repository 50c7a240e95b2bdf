#pragma once
// A fixed-rate loop on the process's monotonic clock (omnidp/clock.hpp: CLOCK_MONOTONIC, or
// the simulated time while a simulator drives it — `omnidp eval --speed`), the one pacer of
// every real-time loop (replay, run-policy and eval through replay).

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
  int64_t next_ns_ = 0;  // monotonic_ns() of the next tick
  uint64_t overruns_ = 0;
};

}  // namespace omnidp
