#pragma once
// The embedded simulator's snapshots over one recorded episode, kept as /raw/sim stores them
// (dataset::SimState): `omnidp generate` labels its demonstrations with them, `omnidp eval
// --record` its trials.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "omnidp/dataset/sim_state.hpp"
#include "omnidp/sim/sim_runner.hpp"
#include "omnidp/sim/tasks/task.hpp"

namespace omnidp::app {

class SimSnapshotLog {
 public:
  /// Keeps a snapshot stamped `t_ns` (host clock). A snapshot with no bodies or time, one no
  /// newer in simulated time than the last kept, one whose bodies differ in number from the
  /// first, or one not after the last stamp is left out. Any thread.
  void add(const sim::SimRunner::Snapshot& snapshot, int64_t t_ns);
  /// The latest kept; nullopt before the first.
  std::optional<sim::SimRunner::Snapshot> last() const;
  /// /raw/sim for the saved episode at `episode`: the snapshots stamped within its first and
  /// last LiDAR frame, the layout's geometry, and the verdict given (success 1 / 0).
  dataset::SimState sim_state(const std::filesystem::path& episode, const std::string& task,
                              const sim::tasks::TaskLayout& layout, int success,
                              const std::string& verdict) const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> names_;
  std::vector<int64_t> t_ns_;
  std::vector<double> pose_;  // S × O × 7
  std::vector<double> base_;  // S × 4
  std::optional<sim::SimRunner::Snapshot> last_;
};

}  // namespace omnidp::app
