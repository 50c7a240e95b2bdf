// The episode preview: a title, labels and legends drawn with the font; without a font the same
// picture, unlabelled (never no picture).
#include <gtest/gtest.h>

#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "omnidp/validation/preview.hpp"
#include "test_support.hpp"

using namespace omnidp;

namespace {
// Pixels darker than mid-grey in a band of rows: text on the white background.
int dark_pixels(const validation::Image& img, int y0, int y1, int x0, int x1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const auto c = img.at(x, y);
      n += c.r + c.g + c.b < 3 * 128;
    }
  return n;
}
}  // namespace

TEST(Preview, HasATitleAxesAndLegendsInTheFont) {
  test::TempDir dir;
  sim::SyntheticEpisodeOptions so;
  so.duration_s = 2;
  dataset::EpisodeWriterOptions o;
  o.sync_to_disk = false;
  o.task = "label test";
  dataset::EpisodeWriter w(dir.path(), robot::RobotModel::g1().joint_names(), o);
  sim::write_synthetic_episode(w, so);
  const auto file = w.finalize();
  validation::PreviewOptions po;
  ASSERT_TRUE(validation::Font().ok()) << validation::Font().error();
  const auto img = validation::render_preview(file, po);
  EXPECT_EQ(img.width, 960);
  EXPECT_EQ(img.height, 480 + 40);
  EXPECT_GT(dark_pixels(img, 8, 34, 0, 400), 200);                 // the title
  EXPECT_GT(dark_pixels(img, 40 + 430, 40 + 478, 490, 950), 300);  // the joint legend
  EXPECT_GT(dark_pixels(img, 40 + 420, 40 + 480, 520, 960), 0);    // the time axis' labels

  po.font = dir.path() / "no-such-font.ttf";
  const auto bare = validation::render_preview(file, po);
  EXPECT_EQ(bare.height, 480);  // no title bar, the panels all the same
  EXPECT_FALSE(validation::Font(po.font).ok());
  EXPECT_NE(validation::Font(po.font).error().find("no-such-font.ttf"), std::string::npos);
}
