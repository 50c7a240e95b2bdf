// The process's clocks (omnidp/clock.hpp), on the host and driven by a simulator. Each test runs
// as its own process (gtest_discover_tests), so the simulated clock of one never reaches another.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "omnidp/clock.hpp"

using namespace omnidp;

namespace {
// Stops the simulated clock however the test leaves.
struct SimulatedClockScope {
  SimulatedClockScope() { start_simulated_clock(); }
  ~SimulatedClockScope() { stop_simulated_clock(); }
};
constexpr int64_t kStep = 2'000'000;  // 2 ms, the simulator's physics step
}  // namespace

TEST(Clock, HostTimeIsTheMonotonicClockPlusOneOffset) {
  const int64_t a = host_time_ns() - monotonic_ns();
  const int64_t b = host_time_ns() - monotonic_ns();
  EXPECT_NEAR(static_cast<double>(a), static_cast<double>(b), 1e6);
  EXPECT_FALSE(simulated_clock());
}

// Driven, the clocks stand still but for the steps: never past the next step's time before the
// simulator gets there, and strictly increasing (no two stamps tie).
TEST(Clock, ASimulatedClockAdvancesWithTheStepsOnly) {
  const int64_t before = monotonic_ns();
  SimulatedClockScope sim;
  EXPECT_TRUE(simulated_clock());
  EXPECT_THROW(start_simulated_clock(), std::logic_error);
  const int64_t t0 = monotonic_ns();
  EXPECT_GE(t0, before);
  // Host time passes, simulated time does not (no step yet): only the tie-breaking nanosecond.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const int64_t t1 = monotonic_ns();
  EXPECT_GT(t1, t0);
  EXPECT_LT(t1 - t0, 1000);
  for (int k = 1; k <= 500; ++k) {
    advance_simulated_clock(kStep);
    const int64_t t = monotonic_ns();
    EXPECT_GE(t, t0 + k * kStep);
    EXPECT_LT(t, t0 + (k + 1) * kStep);  // not past the next step, however long between
  }
  const int64_t h0 = host_time_ns(), h1 = host_time_ns();
  EXPECT_GT(h1, h0);
  // One simulated second in 500 steps, taken much faster than the host's second.
  EXPECT_GE(monotonic_ns() - t0, 500 * kStep);
  // The time simulated ahead is not a wall-clock step.
  EXPECT_LT(std::abs(wall_clock_step_ns()), 50'000'000);
}

// A sleeper wakes as the simulator steps to its time, not before; on the host's clock it would
// have slept 10 simulated seconds.
TEST(Clock, ASleeperWakesWhenTheSimulatorReachesItsTime) {
  SimulatedClockScope sim;
  const int64_t wake_at = monotonic_ns() + 10'000'000'000;
  std::atomic<int64_t> woke_at{0};
  std::thread sleeper([&] {
    sleep_until_monotonic(wake_at);
    woke_at = monotonic_ns();
  });
  int64_t steps = 0;
  while (monotonic_ns() < wake_at + 10 * kStep) {
    // Only this thread steps the clock: short of the time, the sleeper cannot have woken.
    if (monotonic_ns() < wake_at) {
      EXPECT_EQ(woke_at.load(), 0) << "woke before its time";
    }
    advance_simulated_clock(kStep);
    ++steps;
  }
  // Stepped past its time: it wakes now, not 10 s of the host's later (5 s at most here).
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (woke_at == 0 && std::chrono::steady_clock::now() < give_up) std::this_thread::yield();
  EXPECT_NE(woke_at.load(), 0) << "still asleep on the host's clock";
  sleeper.join();
  EXPECT_GE(woke_at.load(), wake_at);
  EXPECT_GE(steps * kStep, 10'000'000'000 - kStep);
  // sleep_for_ns counts simulated time too, and returns at once for a time passed.
  const int64_t now = monotonic_ns();
  sleep_until_monotonic(now - 1);
  sleep_for_ns(0);
  EXPECT_LT(monotonic_ns() - now, kStep);
}

// Stopped, the clocks go on at the host's pace from the simulated time reached: never back.
TEST(Clock, AfterTheSimulationTheClocksGoOnFromWhereItLeftThem) {
  int64_t ahead_at_stop = 0;
  {
    SimulatedClockScope sim;
    for (int k = 0; k < 5000; ++k) advance_simulated_clock(kStep);  // 10 s simulated
    ahead_at_stop = monotonic_ns();
  }
  EXPECT_FALSE(simulated_clock());
  const int64_t after = monotonic_ns();
  EXPECT_GT(after, ahead_at_stop);
  EXPECT_LT(after - ahead_at_stop, 1'000'000'000);
  // A sleeper wakes on the host's clock again, a short time later.
  sleep_for_ns(1'000'000);
  EXPECT_GE(monotonic_ns(), after + 1'000'000);
  // A second simulation starts where the clock stands.
  SimulatedClockScope again;
  EXPECT_GE(monotonic_ns(), after);
  advance_simulated_clock(kStep);
  EXPECT_GE(monotonic_ns(), after + kStep);
}

// The sleepers still asleep when the simulation stops wake on the host's clock.
TEST(Clock, StoppingTheSimulationReleasesItsSleepers) {
  start_simulated_clock();
  const int64_t wake_at = monotonic_ns() + 1'000'000;  // 1 ms: never stepped to
  std::atomic<bool> woke{false};
  std::thread sleeper([&] {
    sleep_until_monotonic(wake_at);
    woke = true;
  });
  stop_simulated_clock();
  sleeper.join();
  EXPECT_TRUE(woke);
  EXPECT_GE(monotonic_ns(), wake_at);
}
