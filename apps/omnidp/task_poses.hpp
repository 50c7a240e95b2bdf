#pragma once
// The simulator's free bodies as the poses the task predicates judge (sim::tasks is pure and does
// not know the simulator's types).

#include <vector>

#include "omnidp/sim/mujoco_world.hpp"
#include "omnidp/sim/tasks/task.hpp"

namespace omnidp::app {

inline std::vector<sim::tasks::BodyPose> task_poses(
    const std::vector<sim::World::FreeBody>& bodies) {
  std::vector<sim::tasks::BodyPose> poses;
  poses.reserve(bodies.size());
  for (const auto& b : bodies) poses.push_back({b.name, b.pos, b.quat});
  return poses;
}

}  // namespace omnidp::app
