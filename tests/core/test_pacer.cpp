// FixedRatePacer: the one pacer of the real-time loops (session, replay, run-policy).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "omnidp/pacer.hpp"

using omnidp::FixedRatePacer;

TEST(FixedRatePacer, RefusesRatesThatAreNotFiniteAndPositive) {
  for (double hz : {0.0, -10.0, std::nan(""), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(FixedRatePacer{hz}, std::invalid_argument) << hz;
  EXPECT_EQ(FixedRatePacer(100).period(), std::chrono::milliseconds(10));
}

// A step longer than the period is one overrun; the schedule restarts from then, so the next
// tick is a whole period later (no burst of late ticks catching up).
TEST(FixedRatePacer, AnOverrunRestartsTheScheduleInsteadOfCatchingUp) {
  FixedRatePacer pacer(10);  // 100 ms
  // The step's own work, here 2.5 periods of it.
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  EXPECT_FALSE(pacer.wait());
  EXPECT_EQ(pacer.overruns(), 1u);
  const auto before = std::chrono::steady_clock::now();
  EXPECT_TRUE(pacer.wait());  // caught up, two more ticks would be due: it sleeps instead
  EXPECT_GE(std::chrono::steady_clock::now() - before, std::chrono::milliseconds(90));
  EXPECT_EQ(pacer.overruns(), 1u);
}
