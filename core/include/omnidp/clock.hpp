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
// pacing that are never stored. Sleep on it with sleep_until_monotonic / sleep_for_ns, which
// follow the simulated clock below (std::this_thread's sleeps do not).
//
// The simulated clock (`omnidp generate --speed S`, S other than 1): while a simulator drives
// it — from start_simulated_clock() to stop_simulated_clock() — both clocks above advance with
// the simulation, not with the host: the simulator calls advance_simulated_clock(dt_ns) after
// each physics step, and between two steps the clocks run on at the simulation's recent pace,
// never reaching the next step's time before the simulator does. So every stamp, deadline and
// sleep of the process (the control loop, the XR trace, the recorder, the simulator's own
// sensor clock) agrees with the simulated time however fast it runs. Readings stay strictly
// increasing while simulated, so that two stamps never tie. Before the start and after the stop
// the clocks run at the host's pace again, on from where they stand (never backwards): their
// offset from CLOCK_MONOTONIC is the time simulated ahead of (or behind) the host.

#include <cstdint>

namespace omnidp {

/// Now on the process's step-free host clock [UNIX ns]; the simulated time while simulated.
/// Thread-safe.
int64_t host_time_ns();

/// CLOCK_REALTIME minus the host clock's reading of CLOCK_MONOTONIC now [ns]: about 0 until the
/// wall clock is stepped, then the sum of the steps since the process's first stamp (the time a
/// simulated clock ran ahead is not a step).
int64_t wall_clock_step_ns();

/// Now [ns] for durations and deadlines only, never stored: CLOCK_MONOTONIC, shifted by the
/// time simulated ahead of the host; the simulated time while simulated. Thread-safe.
int64_t monotonic_ns();

/// Sleeps until monotonic_ns() reaches t_ns (on the simulated clock: until the simulator has
/// stepped there, or its pace says it has; returns at once when t_ns has passed).
void sleep_until_monotonic(int64_t t_ns);
/// Sleeps for duration_ns of monotonic_ns() (simulated time while simulated).
void sleep_for_ns(int64_t duration_ns);

/// The simulator takes over both clocks, from where they stand. Throws std::logic_error if a
/// simulator drives them already (one per process).
void start_simulated_clock();
/// The simulator stepped dt_ns (> 0) of simulated time; wakes the sleepers that are due.
void advance_simulated_clock(int64_t dt_ns);
/// The host's pace again, on from the simulated time reached; wakes every sleeper. No-op when
/// not simulated.
void stop_simulated_clock();
/// Whether a simulator drives the clocks now.
bool simulated_clock();

}  // namespace omnidp
