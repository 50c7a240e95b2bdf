#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "omnidp/lidar/frame_assembler.hpp"

using namespace omnidp::lidar;

namespace {

constexpr uint64_t kMs = 1'000'000;

// A MID-360-like stream: packets of 96 points every 0.48 ms, 200k points/s.
struct Packet {
  LivoxHeader header;
  PointBuffer points;
};
std::vector<Packet> stream(uint64_t start_ns, int packets) {
  std::vector<Packet> out;
  for (int k = 0; k < packets; ++k) {
    Packet p;
    p.header.udp_cnt = static_cast<uint16_t>(k);
    p.header.timestamp_ns = start_ns + static_cast<uint64_t>(k) * 480'000;
    for (int i = 0; i < 96; ++i) {
      p.points.xyz.insert(p.points.xyz.end(), {0.1f * i, 0.0f, static_cast<float>(k)});
      p.points.t_ns.push_back(p.header.timestamp_ns + static_cast<uint64_t>(i) * 5'000);
      p.points.reflectivity.push_back(1);
    }
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<AssembledFrame> run(const std::vector<Packet>& packets) {
  FrameAssembler a;
  std::vector<AssembledFrame> frames;
  for (const auto& p : packets) {
    a.add(p.header, p.points);
    for (auto& f : a.take_ready()) frames.push_back(std::move(f));
  }
  a.flush();
  for (auto& f : a.take_ready()) frames.push_back(std::move(f));
  return frames;
}

}  // namespace

TEST(FrameAssembler, CutsFramesAtPeriodBoundariesOfSensorTime) {
  // 1 s of data starting 30 ms into a period.
  const auto frames = run(stream(10'030 * kMs, 2084));
  ASSERT_EQ(frames.size(), 11u);
  EXPECT_EQ(frames[0].start_ns, 10'000 * kMs);
  EXPECT_EQ(frames[1].start_ns, 10'100 * kMs);
  size_t total = 0;
  for (const auto& f : frames) {
    total += f.points.size();
    for (uint64_t t : f.points.t_ns) {
      ASSERT_GE(t, f.start_ns);
      ASSERT_LT(t, f.end_ns);
    }
    EXPECT_EQ(f.lost_packets, 0u);
  }
  EXPECT_EQ(total, 2084u * 96);
  EXPECT_NEAR(static_cast<double>(frames[5].points.size()), 20000.0, 200.0);  // 200k pts/s
}

TEST(FrameAssembler, ReorderingWithinTheWindowGivesTheSameFrames) {
  auto packets = stream(0, 1000);
  const auto in_order = run(packets);
  // Swap neighbours up to 10 packets (5 ms) apart.
  std::mt19937 rng(3);
  for (size_t i = 0; i + 10 < packets.size(); i += 7)
    std::swap(packets[i], packets[i + rng() % 10]);
  const auto shuffled = run(packets);
  ASSERT_EQ(shuffled.size(), in_order.size());
  for (size_t k = 0; k < in_order.size(); ++k) {
    EXPECT_EQ(shuffled[k].start_ns, in_order[k].start_ns);
    auto a = in_order[k].points.t_ns, b = shuffled[k].points.t_ns;
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b) << "frame " << k;
    EXPECT_EQ(shuffled[k].lost_packets, 0u);
  }
}

TEST(FrameAssembler, CountsLostPacketsAndLatePoints) {
  auto packets = stream(0, 800);
  // Lose packets 100..104 and 300; deliver packet 50 far too late (after 100 ms more data).
  Packet late = packets[50];
  std::vector<Packet> sent;
  for (size_t i = 0; i < packets.size(); ++i)
    if (i != 50 && !(i >= 100 && i <= 104) && i != 300) sent.push_back(packets[i]);
  sent.insert(sent.begin() + 500, late);
  FrameAssembler a;
  for (const auto& p : sent) a.add(p.header, p.points);
  a.flush();
  EXPECT_EQ(a.stats().late_points, 96u);
  EXPECT_EQ(a.stats().lost_packets, 7u);  // 5 + 1 + the late one, missing from its frame
  const auto frames = a.take_ready();
  EXPECT_EQ(frames[0].lost_packets, 6u);  // packet 50 (late) and 100..104, all in 0..100 ms
  EXPECT_EQ(frames[1].lost_packets, 1u);  // packet 300 at 144 ms
}

TEST(FrameAssembler, RestartsWhenTheSensorClockJumps) {
  FrameAssembler a;
  auto first = stream(1'000 * kMs, 300);
  auto second = stream(900'000 * kMs, 300);
  for (const auto& p : first) a.add(p.header, p.points);
  for (const auto& p : second) a.add(p.header, p.points);
  a.flush();
  EXPECT_EQ(a.stats().restarts, 1u);
  EXPECT_EQ(a.stats().late_points, 0u);
  const auto frames = a.take_ready();
  EXPECT_EQ(frames.back().start_ns / kMs, 900'100u);
}

TEST(ClockMapper, TracksTheLeastDelayedPacket) {
  ClockMapper c(1'000'000'000);
  c.observe(1000, 5000 + 300);  // delays 300, 100, 250 on top of offset 5000 - 1000
  c.observe(2000, 6000 + 100);
  c.observe(3000, 7000 + 250);
  EXPECT_EQ(c.offset_ns(), 4100);
  EXPECT_EQ(c.to_host(10'000), 14'100);
  // The window forgets old minima (drift).
  c.observe(3'000'000'000ull, 3'000'004'000 + 200);
  EXPECT_EQ(c.offset_ns(), 4200);
}

TEST(ClockMapper, APowerCycledSensorIsMappedAtOnce) {
  // A sensor whose clock ran 1000 s ahead of the host clock's start, then restarts near 0 after
  // 2 s of silence. Network delay 100 us.
  const int64_t host0 = 1'800'000'000'000'000'000;
  ClockMapper c;  // 10 s window
  for (int i = 0; i < 100; ++i)
    c.observe(1'000'000'000'000ull + i * 10'000'000ull, host0 + i * 10'000'000 + 100'000);
  const int64_t before = c.offset_ns();
  EXPECT_EQ(before, host0 - 1'000'000'000'000 + 100'000);
  const int64_t host1 = host0 + 3'000'000'000;  // 2 s silent after 1 s
  c.observe(5'000'000ull, host1 + 100'000);
  EXPECT_EQ(c.restarts(), 1u);
  EXPECT_EQ(c.to_host(5'000'000ull), host1 + 100'000);  // not 1000 s in the past
  c.observe(15'000'000ull, host1 + 10'000'000 + 50'000);
  EXPECT_EQ(c.to_host(15'000'000ull), host1 + 10'000'000 + 50'000);
}

TEST(ClockMapper, AStalledReceiverKeepsTheOffset) {
  // The receiver stops reading for 2 s and then takes the queued packets: they only look late.
  ClockMapper c;
  for (int i = 0; i < 100; ++i)
    c.observe(1'000'000'000ull + i * 1'000'000ull, 5'000'000'000 + i * 1'000'000);
  const int64_t offset = c.offset_ns();
  for (int i = 100; i < 200; ++i)
    c.observe(1'000'000'000ull + i * 1'000'000ull, 7'100'000'000 + i * 10'000);
  EXPECT_EQ(c.offset_ns(), offset);
  EXPECT_EQ(c.restarts(), 0u);
  // A clock set forward (time sync): its smaller offset holds from the first packet.
  c.observe(9'000'000'000ull, 7'200'000'000);
  EXPECT_EQ(c.offset_ns(), 7'200'000'000 - 9'000'000'000);
  EXPECT_EQ(c.restarts(), 0u);
}
