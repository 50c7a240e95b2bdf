// converters::parse_*_selection, to_text, width and columns: the typed --state / --action.
#include <gtest/gtest.h>

#include <stdexcept>

#include "omnidp/converters/selection.hpp"
#include "omnidp/g1_layout.hpp"

using namespace omnidp;
using namespace omnidp::converters;

TEST(Selection, ParsesInOrderAndWritesTheSameText) {
  const auto s = parse_state_selection("upper,loco_velocity,qpos");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0], StatePart::kUpper);
  EXPECT_EQ(s[1], StatePart::kLocoVelocity);
  EXPECT_EQ(s[2], StatePart::kQpos);
  EXPECT_EQ(to_text(s), "upper,loco_velocity,qpos");
  EXPECT_EQ(width(s), g1::kNumUpperBody + 3 + g1::kNumJoints);
  const auto a = parse_action_selection("hands,loco");
  EXPECT_EQ(to_text(a), "hands,loco");
  EXPECT_EQ(width(a), g1::kNumHandTargets + g1::kLocoDim);
}

TEST(Selection, ColumnsComeFromTheirSourceRows) {
  const Columns arms = columns(StatePart::kArms);
  EXPECT_EQ(arms.source, Source::kQpos);
  EXPECT_EQ(arms.first, g1::kFirstLeftArm);
  EXPECT_EQ(arms.count, g1::kNumArmTargets);
  const Columns hands = columns(ActionPart::kHands);
  EXPECT_EQ(hands.source, Source::kAction);
  EXPECT_EQ(hands.first, g1::kNumArmTargets);  // /action: 14 arm targets, then 14 hand targets
  const Columns hands_state = columns(StatePart::kHands);
  EXPECT_EQ(hands_state.first, g1::kFirstLeftHand);
  EXPECT_EQ(columns(ActionPart::kLocoVelocity).count, 3);
  EXPECT_EQ(columns(ActionPart::kLocoHeight).source, Source::kLocoHeight);  // height, flag
  EXPECT_EQ(width(parse_action_selection("upper,loco_velocity,loco_height")), 33);
}

TEST(Selection, RefusesUnknownAndEmptyParts) {
  try {
    parse_state_selection("qpos,bogus");
    FAIL() << "accepted bogus";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(
        e.what(),
        "--state: unknown part 'bogus' (use qpos, upper, arms, hands, loco, loco_velocity, "
        "loco_height)");
  }
  // qpos is a state part only: the action has no joint positions of its own.
  EXPECT_THROW(parse_action_selection("qpos"), std::invalid_argument);
  EXPECT_THROW(parse_action_selection(""), std::invalid_argument);
  EXPECT_THROW(parse_state_selection("qpos,,arms"), std::invalid_argument);
}
