// LowState_.tick mapped to the host clock (robot/tick_clock.hpp): directly, and on DDS from the
// CycloneDDS peer with busy loops on every core.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "omnidp/robot/tick_clock.hpp"
#include "robot_test_util.hpp"

using namespace omnidp::robot;

namespace {
double p99(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(0.99 * static_cast<double>(v.size() - 1))];
}
}  // namespace

TEST(TickClock, UndoesReceiptDelaysOfABusyHost) {
  TickClock clock;
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> small(1.0 / 200e3);  // ~0.2 ms
  std::uniform_real_distribution<double> big(10e6, 210e6);   // stalls of 10..210 ms
  const int64_t host0 = 1'765'000'000'000'000'000;
  const uint32_t tick0 = 4'294'960'000u;  // wraps after 7.3 s
  std::vector<double> err_stamp, err_receipt;
  for (int64_t k = 0; k < 10'000; ++k) {                   // 20 s at 500 Hz
    const int64_t sent = host0 + k * 2'000'000 + 300'000;  // 0.3 ms into its tick
    const uint32_t tick = tick0 + static_cast<uint32_t>(k * 2);
    const double delay = (k % 97 < 10 ? big(rng) : 0) + 50e3 + small(rng);
    const int64_t receipt = sent + static_cast<int64_t>(delay);
    const int64_t t = clock.stamp(tick, receipt);
    EXPECT_LE(t, receipt);
    if (k >= 500) {  // after the first second
      err_stamp.push_back(std::abs(static_cast<double>(t - sent)));
      err_receipt.push_back(static_cast<double>(receipt - sent));
    }
  }
  EXPECT_TRUE(clock.mapped());
  EXPECT_EQ(clock.resets(), 0u) << "the wrap is not a reset";
  std::printf("stamp error p99 %.3f ms, receipt delay p99 %.1f ms\n", p99(err_stamp) * 1e-6,
              p99(err_receipt) * 1e-6);
  EXPECT_LT(p99(err_stamp), 2e6);
  EXPECT_GT(p99(err_receipt), 50e6);  // the delays were there to undo
}

TEST(TickClock, FallsBackToReceiptWhenTheTickDoesNotRun) {
  TickClock clock;
  int64_t last = 0;
  for (int64_t k = 0; k < 100; ++k) {
    const int64_t receipt = 1'000'000'000 + k * 2'000'000;
    last = clock.stamp(0, receipt);  // a simulator that leaves tick at 0
    EXPECT_EQ(last, receipt);
    EXPECT_FALSE(clock.mapped());
  }
  // A tick that goes back (a reboot) starts over; stamps never go back.
  TickClock c2;
  int64_t prev = 0;
  for (int64_t k = 0; k < 200; ++k) {
    const uint32_t tick = k < 100 ? 5000 + 2 * k : 2 * (k - 100);
    const int64_t t = c2.stamp(tick, 1'000'000'000 + k * 2'000'000);
    EXPECT_GT(t, prev);
    prev = t;
  }
  EXPECT_EQ(c2.resets(), 1u);
  // A tick at 90 % of the host's rate (a simulator below real time): the lag stays that of the
  // last second, not of the window.
  TickClock c3;
  for (int64_t k = 0; k < 10'000; ++k) {
    const int64_t receipt = 1'000'000'000 + k * 2'000'000;
    const int64_t t = c3.stamp(static_cast<uint32_t>(k * 2 * 9 / 10 + 1), receipt);
    if (k > 1000) {
      EXPECT_LE(receipt - t, 110'000'000) << k;
    }
  }
  EXPECT_GT(c3.drifting(), 0u);
}

// The CycloneDDS peer playing the robot at 500 Hz, tick = its monotonic clock in ms, the send
// time in reserve[2..3]; every core of this machine busy meanwhile.
TEST(TickClock, StampsOfACycloneRobotUnderLoad) {
  const int domain = omnidp::test::dds_domain();
  DdsWire wire(omnidp::test::loopback_options(domain));
  std::mutex mu;
  TickClock clock;
  std::vector<double> err_stamp, err_receipt;
  wire.on_low_state(topic::kLowState, [&](const LowState& s, int64_t receipt) {
    const int64_t sent =
        static_cast<int64_t>((static_cast<uint64_t>(s.reserve[3]) << 32) | s.reserve[2]);
    std::lock_guard lock(mu);
    const int64_t t = clock.stamp(s.tick, receipt);
    err_stamp.push_back(std::abs(static_cast<double>(t - sent)));
    err_receipt.push_back(static_cast<double>(receipt - sent));
  });
  std::atomic<bool> stop{false};
  std::vector<std::thread> busy;
  for (unsigned c = 0; c < std::max(2u, std::thread::hardware_concurrency()); ++c)
    busy.emplace_back([&] {
      volatile uint64_t x = 0;
      while (!stop) x = x + 1;
    });
  omnidp::test::ChildProcess peer(
      {OMNIDP_CYCLONE_PEER, std::to_string(domain), "4", "--stamp", "--no-hands"},
      omnidp::test::cyclone_environment());
  peer.wait_output();
  stop = true;
  for (auto& t : busy) t.join();
  std::lock_guard lock(mu);
  ASSERT_GT(err_stamp.size(), 500u);
  // The first second is the mapping settling: judged after it.
  const size_t skip = std::min<size_t>(500, err_stamp.size() / 4);
  std::vector<double> s(err_stamp.begin() + skip, err_stamp.end()),
      r(err_receipt.begin() + skip, err_receipt.end());
  std::printf(
      "%zu states under load: tick stamp error p99 %.3f ms, receipt delay p99 %.3f ms, max %.1f "
      "ms\n",
      s.size(), p99(s) * 1e-6, p99(r) * 1e-6, *std::max_element(r.begin(), r.end()) * 1e-6);
  EXPECT_LT(p99(s), 2e6);
}
