#pragma once
// The clocks of omnidp, one per purpose, each one function (no I/O beyond clock_gettime).
//
// host_time_ns(): the host clock of every time stamp omnidp takes and stores [UNIX ns], one per
// process, that never steps. CLOCK_REALTIME is read once, at the first call in the process, and
// carried on by CLOCK_MONOTONIC from there: a wall-clock step while recording (NTP stepping,
// `date -s`, a laptop resuming) moves no stamp and reorders nothing. NTP's slewing, which
// CLOCK_MONOTONIC follows as well, still reaches the stamps. Two processes started on either
// side of a step differ by that step; omnidp only compares stamps taken in one process.
//
// monotonic_ns(): CLOCK_MONOTONIC [ns since an arbitrary origin], for durations, deadlines and
// pacing that are never stored (std::chrono::steady_clock reads the same clock).

#include <cstdint>

namespace omnidp {

/// Now on the process's step-free host clock [UNIX ns]. Thread-safe.
int64_t host_time_ns();

/// CLOCK_REALTIME minus host_time_ns() now [ns]: about 0 until the wall clock is stepped, then
/// the sum of the steps since the process's first stamp.
int64_t wall_clock_step_ns();

/// CLOCK_MONOTONIC now [ns]: for durations and deadlines only, never stored.
int64_t monotonic_ns();

}  // namespace omnidp
