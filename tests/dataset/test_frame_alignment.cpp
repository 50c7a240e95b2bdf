#include <gtest/gtest.h>

#include <vector>

#include "omnidp/dataset/frame_alignment.hpp"

using namespace omnidp::dataset;

TEST(InterpolationBrackets, WeightsFollowTimeBetweenSamples) {
  const std::vector<int64_t> samples{100, 200, 300};
  const std::vector<int64_t> frames{150, 200, 275};
  const auto b = interpolation_brackets(samples, frames);
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[0].i0, 0);
  EXPECT_EQ(b[0].i1, 1);
  EXPECT_DOUBLE_EQ(b[0].w, 0.5);
  EXPECT_EQ(b[1].i0, 1);  // exactly on a sample: that sample, weight 0
  EXPECT_DOUBLE_EQ(b[1].w, 0.0);
  EXPECT_EQ(b[2].i0, 1);
  EXPECT_DOUBLE_EQ(b[2].w, 0.75);
}

TEST(InterpolationBrackets, HoldsEndsOutsideTheStream) {
  const std::vector<int64_t> samples{100, 200};
  const auto b = interpolation_brackets(samples, std::vector<int64_t>{50, 250});
  EXPECT_EQ(b[0].i0, 0);
  EXPECT_EQ(b[0].i1, 0);
  EXPECT_EQ(b[1].i0, 1);
  EXPECT_EQ(b[1].i1, 1);
}

TEST(InterpolationBrackets, EmptyStreamGivesNoSample) {
  const auto b = interpolation_brackets({}, std::vector<int64_t>{5});
  EXPECT_EQ(b[0].i0, -1);
}

TEST(InterpolationBrackets, RepeatedTimesDoNotDivideByZero) {
  const std::vector<int64_t> samples{100, 100, 100, 200};
  const auto b = interpolation_brackets(samples, std::vector<int64_t>{100, 150});
  EXPECT_EQ(b[0].i0, 2);
  EXPECT_DOUBLE_EQ(b[1].w, 0.5);
  EXPECT_EQ(b[1].i0, 2);
}

TEST(LatestAtOrBefore, PicksTheCommandInForce) {
  const std::vector<int64_t> commands{100, 200, 300};
  const auto k = latest_at_or_before(commands, std::vector<int64_t>{50, 100, 250, 999});
  EXPECT_EQ(k, (std::vector<int64_t>{-1, 0, 1, 2}));
}

TEST(InterpolationBrackets, NothingIsInterpolatedAcrossAGap) {
  // Samples every 2 ms, then a 1 s silence, then 2 ms again; the bound is 100 ms.
  const std::vector<int64_t> samples{0, 2'000'000, 4'000'000, 1'004'000'000, 1'006'000'000};
  const int64_t bound = 100'000'000;
  const std::vector<int64_t> frames{-100'000'000,  -100'000'001,  3'000'000,
                                    4'000'000,     104'000'000,   500'000'000,
                                    1'005'000'000, 1'106'000'000, 1'106'000'001};
  const auto b = interpolation_brackets(samples, frames, bound);
  ASSERT_EQ(b.size(), frames.size());
  EXPECT_EQ(b[0].i0, 0);   // 100 ms before the first sample: held
  EXPECT_EQ(b[1].i0, -1);  // 1 ns further: no value
  EXPECT_EQ(b[2].i0, 1);   // between two samples 2 ms apart
  EXPECT_DOUBLE_EQ(b[2].w, 0.5);
  EXPECT_EQ(b[3].i0, 2);  // exactly on the last sample before the silence: that sample
  EXPECT_EQ(b[3].i1, 2);
  EXPECT_EQ(b[4].i0, -1);  // inside the silence, also within 100 ms of its start
  EXPECT_EQ(b[5].i0, -1);
  EXPECT_EQ(b[6].i0, 3);  // after it
  EXPECT_DOUBLE_EQ(b[6].w, 0.5);
  EXPECT_EQ(b[7].i0, 4);  // 100 ms after the last sample: held
  EXPECT_EQ(b[8].i0, -1);
  // Without a bound, as before: across the silence.
  const auto unbounded = interpolation_brackets(samples, frames);
  EXPECT_EQ(unbounded[4].i0, 2);
  EXPECT_EQ(unbounded[4].i1, 3);
  EXPECT_EQ(unbounded[8].i0, 4);
}

TEST(InterpolationBrackets, FarApartTimesDoNotOverflow) {
  const std::vector<int64_t> samples{INT64_MIN + 1, INT64_MAX - 1};
  const auto b = interpolation_brackets(samples, std::vector<int64_t>{0}, 100);
  EXPECT_EQ(b[0].i0, -1);
  EXPECT_EQ(interpolation_brackets(samples, std::vector<int64_t>{0})[0].i0, 0);
}
