#include "sim_snapshot_log.hpp"

#include <climits>
#include <cmath>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/sim/tasks/evaluation.hpp"

namespace omnidp::app {

void SimSnapshotLog::add(const sim::SimRunner::Snapshot& s, int64_t t_ns) {
  std::lock_guard lock(mutex_);
  if (s.bodies.empty() || !std::isfinite(s.sim_time_s)) return;
  if (last_ && last_->sim_time_s >= s.sim_time_s) return;  // nothing new
  if (names_.empty())
    for (const auto& b : s.bodies) names_.push_back(b.name);
  if (s.bodies.size() != names_.size()) return;
  if (!t_ns_.empty() && t_ns <= t_ns_.back()) return;
  t_ns_.push_back(t_ns);
  for (const auto& b : s.bodies) {
    pose_.insert(pose_.end(), b.pos.begin(), b.pos.end());
    pose_.insert(pose_.end(), b.quat.begin(), b.quat.end());
  }
  base_.insert(base_.end(), s.base_pose.begin(), s.base_pose.end());
  last_ = s;
}

std::optional<sim::SimRunner::Snapshot> SimSnapshotLog::last() const {
  std::lock_guard lock(mutex_);
  return last_;
}

dataset::SimState SimSnapshotLog::sim_state(const std::filesystem::path& episode,
                                            const std::string& task,
                                            const sim::tasks::TaskLayout& layout, int success,
                                            const std::string& verdict) const {
  dataset::SimState st;
  st.task = task;
  st.layout_seed = layout.seed;
  st.geometry = sim::tasks::predicate_geometry(layout);
  st.success = success;
  st.verdict = verdict;
  const dataset::EpisodeReader reader(episode);
  const auto& ft = reader.frame_times();
  const int64_t from = ft.empty() ? INT64_MIN : ft.front(), to = ft.empty() ? INT64_MAX : ft.back();
  std::lock_guard lock(mutex_);
  st.object_names = names_;
  const size_t o = names_.size() * 7;
  for (size_t k = 0; k < t_ns_.size(); ++k) {
    if (t_ns_[k] < from || t_ns_[k] > to) continue;
    st.t_ns.push_back(t_ns_[k]);
    st.object_pose.insert(st.object_pose.end(), pose_.begin() + static_cast<std::ptrdiff_t>(k * o),
                          pose_.begin() + static_cast<std::ptrdiff_t>((k + 1) * o));
    st.base_pose.insert(st.base_pose.end(), base_.begin() + static_cast<std::ptrdiff_t>(k * 4),
                        base_.begin() + static_cast<std::ptrdiff_t>((k + 1) * 4));
  }
  return st;
}

}  // namespace omnidp::app
