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
