#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "omnidp/dataset/format.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;

TEST(Format, EpisodeFileNamesHaveSixDigits) {
  EXPECT_EQ(episode_file_name(0), "episode_000000.h5");
  EXPECT_EQ(episode_file_name(123456), "episode_123456.h5");
}

TEST(Format, ParsesFinishedAndPartialNamesOnly) {
  EXPECT_EQ(parse_episode_index("episode_000042.h5"), 42);
  EXPECT_EQ(parse_episode_index("episode_000042.h5.partial"), 42);
  EXPECT_FALSE(parse_episode_index("episode_42.h5"));
  EXPECT_FALSE(parse_episode_index("episode_000042.h5.bak"));
  EXPECT_FALSE(parse_episode_index("other_000042.h5"));
  EXPECT_FALSE(parse_episode_index("episode_00004x.h5"));
  EXPECT_TRUE(is_partial_file_name("episode_000001.h5.partial"));
  EXPECT_FALSE(is_partial_file_name("episode_000001.h5"));
}

TEST(Format, NextFreeIndexSkipsEveryTakenIndex) {
  omnidp::test::TempDir dir;
  EXPECT_EQ(next_free_episode_index(dir.path()), 0);
  EXPECT_EQ(next_free_episode_index(dir.path() / "missing"), 0);
  std::ofstream(dir.path() / "episode_000000.h5");
  std::ofstream(dir.path() / "episode_000004.h5.partial");
  std::ofstream(dir.path() / "notes.txt");
  EXPECT_EQ(next_free_episode_index(dir.path()), 5);
  std::ofstream(dir.path() / "episode_000007.h5.recovering");
  EXPECT_EQ(next_free_episode_index(dir.path()), 8);
}

TEST(Format, JointNamesAreUniqueAndInContractOrder) {
  const auto& names = joint_names();
  std::set<std::string_view> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), static_cast<size_t>(kNumJoints));
  EXPECT_EQ(names[0], "left_hip_pitch_joint");
  EXPECT_EQ(names[12], "waist_yaw_joint");
  EXPECT_EQ(names[15], "left_shoulder_pitch_joint");
  EXPECT_EQ(names[22], "right_shoulder_pitch_joint");
  EXPECT_EQ(names[28], "right_wrist_yaw_joint");
  EXPECT_EQ(names[29], "left_hand_thumb_0_joint");
  EXPECT_EQ(names[36], "right_hand_thumb_0_joint");
}
