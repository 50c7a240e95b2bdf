#include "omnidp/converters/selection.hpp"

#include <array>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "omnidp/g1_layout.hpp"

namespace omnidp::converters {

namespace {

constexpr std::array<std::pair<StatePart, const char*>, 7> kStateNames{{
    {StatePart::kQpos, "qpos"},
    {StatePart::kUpper, "upper"},
    {StatePart::kArms, "arms"},
    {StatePart::kHands, "hands"},
    {StatePart::kLoco, "loco"},
    {StatePart::kLocoVelocity, "loco_velocity"},
    {StatePart::kLocoHeight, "loco_height"},
}};
constexpr std::array<std::pair<ActionPart, const char*>, 6> kActionNames{{
    {ActionPart::kUpper, "upper"},
    {ActionPart::kArms, "arms"},
    {ActionPart::kHands, "hands"},
    {ActionPart::kLoco, "loco"},
    {ActionPart::kLocoVelocity, "loco_velocity"},
    {ActionPart::kLocoHeight, "loco_height"},
}};

template <typename Part, size_t N>
std::vector<Part> parse(const std::string& text,
                        const std::array<std::pair<Part, const char*>, N>& names,
                        const char* option) {
  std::vector<Part> parts;
  std::stringstream ss(text);
  std::string name;
  while (std::getline(ss, name, ',')) {
    bool known = false;
    for (const auto& [part, n] : names)
      if (name == n) {
        parts.push_back(part);
        known = true;
      }
    if (!known) {
      std::string list;
      for (const auto& [part, n] : names) {
        if (!list.empty()) list += ", ";
        list += n;
      }
      throw std::invalid_argument(std::string(option) + ": unknown part '" + name + "' (use " +
                                  list + ")");
    }
  }
  if (parts.empty()) throw std::invalid_argument(std::string(option) + " is empty");
  return parts;
}

template <typename Part, size_t N>
std::string text(const std::vector<Part>& parts,
                 const std::array<std::pair<Part, const char*>, N>& names) {
  std::string out;
  for (Part p : parts)
    for (const auto& [part, n] : names)
      if (part == p) {
        if (!out.empty()) out += ',';
        out += n;
      }
  return out;
}

}  // namespace

StateSelection parse_state_selection(const std::string& t) {
  return parse(t, kStateNames, "--state");
}
ActionSelection parse_action_selection(const std::string& t) {
  return parse(t, kActionNames, "--action");
}
std::string to_text(const StateSelection& parts) { return text(parts, kStateNames); }
std::string to_text(const ActionSelection& parts) { return text(parts, kActionNames); }

Columns columns(StatePart part) {
  switch (part) {
    case StatePart::kQpos:
      return {Source::kQpos, 0, g1::kNumJoints};
    case StatePart::kUpper:
      return {Source::kQpos, g1::kFirstUpperBodyJoint, g1::kNumUpperBody};
    case StatePart::kArms:
      return {Source::kQpos, g1::kFirstLeftArm, g1::kNumArmTargets};
    case StatePart::kHands:
      return {Source::kQpos, g1::kFirstLeftHand, g1::kNumHandTargets};
    case StatePart::kLoco:
      return {Source::kLoco, 0, g1::kLocoDim};
    case StatePart::kLocoVelocity:
      return {Source::kLoco, 0, 3};
    case StatePart::kLocoHeight:
      return {Source::kLocoHeight, 0, 2};
  }
  throw std::invalid_argument("unknown state part");
}

Columns columns(ActionPart part) {
  switch (part) {
    case ActionPart::kUpper:
      return {Source::kAction, 0, g1::kNumUpperBody};
    case ActionPart::kArms:
      return {Source::kAction, 0, g1::kNumArmTargets};
    case ActionPart::kHands:
      return {Source::kAction, g1::kNumArmTargets, g1::kNumHandTargets};
    case ActionPart::kLoco:
      return {Source::kLoco, 0, g1::kLocoDim};
    case ActionPart::kLocoVelocity:
      return {Source::kLoco, 0, 3};
    case ActionPart::kLocoHeight:
      return {Source::kLocoHeight, 0, 2};
  }
  throw std::invalid_argument("unknown action part");
}

int width(const StateSelection& parts) {
  int w = 0;
  for (StatePart p : parts) w += columns(p).count;
  return w;
}
int width(const ActionSelection& parts) {
  int w = 0;
  for (ActionPart p : parts) w += columns(p).count;
  return w;
}

}  // namespace omnidp::converters
