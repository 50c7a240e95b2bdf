#include "omnidp/clock.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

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

// The simulated clock's state. Off (the common case) a reading is one atomic load more than
// CLOCK_MONOTONIC; on, readings take the mutex.
struct Simulated {
  std::atomic<bool> on{false};
  // monotonic_ns() - CLOCK_MONOTONIC while off: the time simulated ahead of the host [ns].
  std::atomic<int64_t> shift_ns{0};
  std::mutex mutex;
  std::condition_variable stepped;
  int64_t base_ns = 0;       // monotonic_ns() at the last step (simulated)
  int64_t base_real_ns = 0;  // CLOCK_MONOTONIC then
  int64_t step_ns = 0;       // the last step's length (simulated)
  double pace = 1;           // simulated ns per host ns, of the recent steps
  int64_t last_read_ns = std::numeric_limits<int64_t>::min();
  int64_t earliest_sleeper_ns = std::numeric_limits<int64_t>::max();

  // The reading now; the mutex held, on.
  int64_t read_locked() {
    const double since = static_cast<double>(read_ns(CLOCK_MONOTONIC) - base_real_ns) * pace;
    const int64_t ahead =
        std::clamp(static_cast<int64_t>(since), int64_t{0}, std::max<int64_t>(step_ns - 1, 0));
    last_read_ns = std::max(base_ns + ahead, last_read_ns + 1);
    return last_read_ns;
  }
};

Simulated& simulated() {
  static Simulated s;
  return s;
}

// Sleeps on the host clock until monotonic_ns() (off) reaches t_ns.
void sleep_on_host(int64_t t_ns) {
  const int64_t left = t_ns - (read_ns(CLOCK_MONOTONIC) + simulated().shift_ns.load());
  if (left > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(left));
}

}  // namespace

int64_t monotonic_ns() {
  Simulated& s = simulated();
  if (!s.on.load(std::memory_order_acquire))
    return read_ns(CLOCK_MONOTONIC) + s.shift_ns.load(std::memory_order_relaxed);
  std::lock_guard lock(s.mutex);
  if (!s.on.load(std::memory_order_relaxed))
    return read_ns(CLOCK_MONOTONIC) + s.shift_ns.load(std::memory_order_relaxed);
  return s.read_locked();
}

int64_t host_time_ns() {
  const int64_t offset = realtime_offset_ns();  // first: the anchor is taken before the reading
  return monotonic_ns() + offset;
}

int64_t wall_clock_step_ns() {
  const int64_t offset = realtime_offset_ns();
  return read_ns(CLOCK_REALTIME) - (read_ns(CLOCK_MONOTONIC) + offset);
}

void sleep_until_monotonic(int64_t t_ns) {
  Simulated& s = simulated();
  {
    std::unique_lock lock(s.mutex);
    while (s.on.load(std::memory_order_relaxed)) {
      const int64_t now = s.read_locked();
      if (now >= t_ns) return;
      s.earliest_sleeper_ns = std::min(s.earliest_sleeper_ns, t_ns);
      // Within the step under way, the pace says when t_ns comes; beyond it, the step that
      // reaches t_ns wakes the sleeper. At most 10 ms of the host's between looks, in case the
      // simulator stalls.
      double host_wait_ns = 10e6;
      if (t_ns < s.base_ns + s.step_ns)
        host_wait_ns = std::min(host_wait_ns,
                                1000.0 + static_cast<double>(t_ns - now) / std::max(s.pace, 1e-3));
      s.stepped.wait_for(lock, std::chrono::nanoseconds(static_cast<int64_t>(host_wait_ns)));
    }
  }
  sleep_on_host(t_ns);
}

void sleep_for_ns(int64_t duration_ns) {
  if (duration_ns > 0) sleep_until_monotonic(monotonic_ns() + duration_ns);
}

void start_simulated_clock() {
  Simulated& s = simulated();
  std::lock_guard lock(s.mutex);
  if (s.on) throw std::logic_error("start_simulated_clock: a simulator drives the clock already");
  const int64_t real = read_ns(CLOCK_MONOTONIC);
  s.base_ns = std::max(real + s.shift_ns.load(), s.last_read_ns);
  s.base_real_ns = real;
  s.step_ns = 0;
  s.pace = 1;
  s.last_read_ns = s.base_ns;
  s.on.store(true, std::memory_order_release);
}

void advance_simulated_clock(int64_t dt_ns) {
  Simulated& s = simulated();
  bool wake = false;
  {
    std::lock_guard lock(s.mutex);
    if (!s.on || dt_ns <= 0) return;
    const int64_t real = read_ns(CLOCK_MONOTONIC);
    const int64_t real_step = real - s.base_real_ns;
    if (real_step > 0)  // the pace of the last dozen steps or so
      s.pace = 0.9 * s.pace + 0.1 * static_cast<double>(dt_ns) / static_cast<double>(real_step);
    s.base_ns = std::max(s.base_ns + dt_ns, s.last_read_ns);
    s.base_real_ns = real;
    s.step_ns = dt_ns;
    if (s.base_ns >= s.earliest_sleeper_ns) {
      s.earliest_sleeper_ns = std::numeric_limits<int64_t>::max();  // they set it again
      wake = true;
    }
  }
  if (wake) s.stepped.notify_all();
}

void stop_simulated_clock() {
  Simulated& s = simulated();
  {
    std::lock_guard lock(s.mutex);
    if (!s.on) return;
    const int64_t now = s.read_locked();
    // On from the simulated time reached: the next reading off is a little later.
    s.shift_ns.store(now + 1 - read_ns(CLOCK_MONOTONIC));
    s.earliest_sleeper_ns = std::numeric_limits<int64_t>::max();
    s.on.store(false, std::memory_order_release);
  }
  s.stepped.notify_all();
}

bool simulated_clock() { return simulated().on.load(std::memory_order_acquire); }

}  // namespace omnidp
