#include "omnidp/robot/tick_clock.hpp"

#include <algorithm>

namespace omnidp::robot {

void TickClock::reset(uint32_t tick) {
  recent_.clear();
  tick_ms_ = 0;
  last_tick_ = tick;
  if (started_) ++resets_;
  started_ = true;
}

int64_t TickClock::stamp(uint32_t tick, int64_t receive_ns) {
  if (!started_) reset(tick);
  const auto delta = static_cast<int32_t>(tick - last_tick_);  // wraps at 2^32 ms (49.7 days)
  if (delta < 0)
    reset(tick);  // went back: a new clock
  else
    tick_ms_ += delta;
  last_tick_ = tick;
  int64_t out = receive_ns;
  mapped_ = false;
  if (tick_ms_ > 0) {  // the tick advances: map it
    const int64_t tick_ns = tick_ms_ * 1'000'000;
    const int64_t offset = receive_ns - tick_ns;
    while (!recent_.empty() && recent_.front().first < receive_ns - options_.window_ns)
      recent_.pop_front();
    while (!recent_.empty() && recent_.back().second >= offset) recent_.pop_back();
    recent_.emplace_back(receive_ns, offset);
    // The deque's offsets increase: the first one inside the recent stretch is its minimum.
    int64_t offset_used = recent_.front().second;
    for (const auto& [host, off] : recent_)
      if (host >= receive_ns - options_.recent_ns) {
        if (off - offset_used > options_.drift_ns) {
          offset_used = off;
          ++drifting_;
        }
        break;
      }
    const int64_t mapped = tick_ns + offset_used;
    if (receive_ns - mapped > options_.max_lag_ns) {
      reset(tick);  // the tick runs slower than the host (a simulator below real time)
    } else {
      out = mapped;
      mapped_ = true;
    }
  }
  if (last_stamp_ != INT64_MIN) out = std::max(out, last_stamp_ + 1);
  out = std::min(out, receive_ns);
  last_stamp_ = out;
  return out;
}

}  // namespace omnidp::robot
