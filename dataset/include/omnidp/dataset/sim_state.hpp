#pragma once
// /raw/sim: what the simulator knew during an episode of a simulated task (docs/format.md) —
// every movable object's pose in the world at the snapshot times, and the task's verdict. Real
// robots' episodes have no such group. Written once, when the episode is labelled by the
// task's predicate (`omnidp generate`), into the saved file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace omnidp::dataset {

struct SimState {
  std::string task;                       // "pick-place", ... (attribute of /raw/sim)
  uint64_t layout_seed = 0;               // the task's layout (attribute)
  std::vector<std::string> object_names;  // O names: /raw/sim/object_names
  std::vector<int64_t> t_ns;              // S snapshot times, host clock, increasing
  std::vector<double> object_pose;        // S × O × 7: x, y, z [m], qw, qx, qy, qz (world)
  std::vector<double> base_pose;          // S × 4: the robot's pelvis x, y, z [m], yaw [rad]
                                          // (world); empty: not known (older files)
  int success = -1;                       // the verdict: 1, 0 (root attribute `success` too)
  std::string verdict;                    // the predicate's one-line summary (attribute)
  /// The task's fixed geometry the predicate judges against, as float64 attributes of /raw/sim
  /// (pick-place: zone_center [x, y], zone_half_size, table_top_z, rest_tolerance_m [m]).
  std::vector<std::pair<std::string, std::vector<double>>> geometry;
};

/// Adds /raw/sim to a saved (closed) episode and sets its `success` attribute to the verdict.
/// Throws EpisodeError naming the file: it cannot be opened for writing, it already has
/// /raw/sim, or the arrays disagree in size (the file is left unchanged then).
void write_sim_state(const std::filesystem::path& episode, const SimState& state);

/// The group of an episode; nullopt when it has none. Throws EpisodeError naming the file and
/// dataset when it is there but malformed.
std::optional<SimState> read_sim_state(const std::filesystem::path& episode);

}  // namespace omnidp::dataset
