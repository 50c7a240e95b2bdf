#include "omnidp/clock.hpp"

#include <time.h>

namespace omnidp {
namespace {

int64_t read_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// CLOCK_REALTIME - CLOCK_MONOTONIC at the first call: the wall clock read on both sides of the
// monotonic one, their midpoint taken.
int64_t realtime_offset_ns() {
  static const int64_t offset = [] {
    const int64_t before = read_ns(CLOCK_REALTIME);
    const int64_t mono = read_ns(CLOCK_MONOTONIC);
    const int64_t after = read_ns(CLOCK_REALTIME);
    return before + (after - before) / 2 - mono;
  }();
  return offset;
}

}  // namespace

int64_t host_time_ns() {
  const int64_t offset = realtime_offset_ns();  // first: the anchor is taken before the reading
  return read_ns(CLOCK_MONOTONIC) + offset;
}

int64_t monotonic_ns() { return read_ns(CLOCK_MONOTONIC); }

int64_t wall_clock_step_ns() {
  const int64_t host = host_time_ns();
  return read_ns(CLOCK_REALTIME) - host;
}

}  // namespace omnidp
