#pragma once
// What an export takes as its state and its action: parts of an episode's frame-aligned rows
// (docs/format.md), in the order given, concatenated. Widths from omnidp/g1_layout.hpp.
//
//   part           state: from /observations/qpos [rad]     action: from /action [rad]
//   qpos           all 43 joints                            —
//   upper          the 28 upper-body joints (arms, hands)   the 28 upper-body targets
//   arms           the 14 arm joints                        the 14 arm targets
//   hands          the 14 Dex3 hand joints                  the 14 hand targets
//   loco           /loco_command: vx, vy [m/s], dyaw [rad/s], height [m]
//   loco_velocity  /loco_command's vx, vy, dyaw (no height: NaN where none was commanded)
//   loco_height    /loco_command's height [m] and whether one is commanded: (height, 1), or
//                  (0, 0) where none was (the 0 marks it missing; a trainer masks it by the flag)

#include <string>
#include <vector>

namespace omnidp::converters {

enum class StatePart { kQpos, kUpper, kArms, kHands, kLoco, kLocoVelocity, kLocoHeight };
enum class ActionPart { kUpper, kArms, kHands, kLoco, kLocoVelocity, kLocoHeight };

using StateSelection = std::vector<StatePart>;
using ActionSelection = std::vector<ActionPart>;

/// "qpos,loco" -> {kQpos, kLoco}. Throws std::invalid_argument naming the option (--state,
/// --action), the unknown part and the known ones; an empty text is refused too.
StateSelection parse_state_selection(const std::string& text);
ActionSelection parse_action_selection(const std::string& text);

/// The comma-separated names, as parse_*_selection reads them.
std::string to_text(const StateSelection& parts);
std::string to_text(const ActionSelection& parts);

/// Columns of the assembled rows ({kQpos, kLoco} -> 47).
int width(const StateSelection& parts);
int width(const ActionSelection& parts);

/// Where a part's columns come from: a source row and a column range of it (kLocoHeight: the
/// loco row's height and its flag, computed).
enum class Source { kQpos, kAction, kLoco, kLocoHeight };
struct Columns {
  Source source;
  int first, count;
};
Columns columns(StatePart part);
Columns columns(ActionPart part);

}  // namespace omnidp::converters
