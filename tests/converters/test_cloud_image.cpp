// The rendered camera stand-ins: where a point lands and what grey it gets (cloud_image.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "omnidp/converters/cloud_image.hpp"

namespace omnidp::converters {
namespace {

struct Image {
  int size;
  std::vector<uint8_t> rgb;
  uint8_t at(int row, int col) const { return rgb[(static_cast<size_t>(row) * size + col) * 3]; }
  int lit() const {
    int n = 0;
    for (size_t i = 0; i < rgb.size(); i += 3) n += rgb[i] > 0;
    return n;
  }
};

Image render(std::vector<float> xyz, CloudImageKind kind, int size = 84, double range = 1.3) {
  Image im{size, std::vector<uint8_t>(static_cast<size_t>(size) * size * 3, 7)};
  render_cloud_image(xyz, {kind, size, range}, im.rgb);
  return im;
}

TEST(CloudImage, EgoDepthPutsAPointAheadInTheCentreGreyByNearness) {
  const auto near = render({0.2f, 0, 0}, CloudImageKind::kEgoDepth);
  const auto far = render({1.2f, 0, 0}, CloudImageKind::kEgoDepth);
  EXPECT_EQ(near.lit(), 1);
  EXPECT_GT(near.at(42, 42), far.at(42, 42));
  EXPECT_EQ(near.at(42, 42), 1 + std::lround(254 * (1 - 0.2 / 1.3)));
  EXPECT_EQ(near.at(0, 0), 0);  // the rest cleared, not left as it was
}

TEST(CloudImage, EgoDepthUndoesTheUpsideDownMount) {
  // Sensor -z is up for the robot: image top. Sensor -y is the robot's left: image left.
  const auto up = render({0.5f, 0, -0.3f}, CloudImageKind::kEgoDepth);
  const auto left = render({0.5f, -0.3f, 0}, CloudImageKind::kEgoDepth);
  int up_row = -1, left_col = -1;
  for (int r = 0; r < 84; ++r)
    for (int c = 0; c < 84; ++c) {
      if (up.at(r, c)) up_row = r;
      if (left.at(r, c)) left_col = c;
    }
  EXPECT_GE(up_row, 0);
  EXPECT_LT(up_row, 42);
  EXPECT_GE(left_col, 0);
  EXPECT_LT(left_col, 42);
}

TEST(CloudImage, EgoDepthNearestWinsAndBehindOrBeyondIsLeftOut) {
  const auto im =
      render({0.9f, 0, 0, 0.3f, 0, 0, -0.5f, 0, 0, 2.0f, 0, 0}, CloudImageKind::kEgoDepth);
  EXPECT_EQ(im.lit(), 1);
  EXPECT_EQ(im.at(42, 42), 1 + std::lround(254 * (1 - 0.3 / 1.3)));
}

TEST(CloudImage, TopViewPutsForwardUpAndGreyByHeight) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto im = render({0.6f, 0, 0.5f, 0.6f, 0, -0.5f, nan, 0, 0}, CloudImageKind::kTop);
  EXPECT_EQ(im.lit(), 1);  // both points on one pixel, the NaN left out
  const int row = static_cast<int>(std::floor(42 - 0.6 / 1.3 * 42));
  // The higher one (sensor z = -0.5: up 0.5 m) wins.
  EXPECT_EQ(im.at(row, 42), 1 + std::lround(254 * (0.5 + 1.3) / 2.6));
}

TEST(CloudImage, RefusesAWrongBufferAndBadOptions) {
  std::vector<uint8_t> small(10);
  const std::vector<float> one{0.5f, 0, 0};
  EXPECT_THROW(render_cloud_image(one, {CloudImageKind::kTop, 84, 1.3}, small),
               std::invalid_argument);
  std::vector<uint8_t> rgb(84 * 84 * 3);
  EXPECT_THROW(render_cloud_image(one, {CloudImageKind::kTop, 84, 0.0}, rgb),
               std::invalid_argument);
  EXPECT_THROW(parse_cloud_image_kind("side"), std::invalid_argument);
  EXPECT_EQ(parse_cloud_image_kind(to_text(CloudImageKind::kEgoDepth)), CloudImageKind::kEgoDepth);
}

}  // namespace
}  // namespace omnidp::converters
