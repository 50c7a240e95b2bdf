#include "omnidp/sim/tasks/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace omnidp::sim::tasks {

SuccessInterval wilson_interval(int successes, int trials, double z) {
  if (trials <= 0 || successes < 0 || successes > trials) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const double n = trials, p = successes / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  // At 0 and N the interval touches the bound exactly (rounding could leave it a hair off).
  return {p, successes == 0 ? 0.0 : std::max(0.0, centre - half),
          successes == trials ? 1.0 : std::min(1.0, centre + half)};
}

std::string to_text(TrialEnd end) {
  switch (end) {
    case TrialEnd::kSuccess:
      return "success";
    case TrialEnd::kTimeLimit:
      return "time limit";
    case TrialEnd::kPolicyEnd:
      return "policy ended";
    case TrialEnd::kStopped:
      return "stopped";
    case TrialEnd::kCollision:
      return "collision";
  }
  return "?";
}

TrialCounts count_trials(const std::vector<TrialResult>& trials) {
  TrialCounts c;
  for (const auto& t : trials) {
    if (t.end == TrialEnd::kStopped) continue;
    ++c.trials;
    if (t.success) ++c.successes;
  }
  return c;
}

std::string carried_object(TaskKind kind) { return kind == TaskKind::kPickPlace ? "box" : "cup"; }

double turn_toward_object(const TaskLayout& layout, const std::array<double, 4>& start,
                          const std::array<double, 4>& now) {
  const std::string carried = carried_object(layout.kind);
  constexpr double kTwoPi = 2 * 3.14159265358979323846;
  for (const auto& o : layout.objects)
    if (o.name == carried) {
      const double bearing =
          std::remainder(std::atan2(o.pos[1] - start[1], o.pos[0] - start[0]) - start[3], kTwoPi);
      // + 0.0: no turn is +0 on either side (copysign(1, −b) · 0 is −0).
      return std::copysign(1.0, bearing) * std::remainder(now[3] - start[3], kTwoPi) + 0.0;
    }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string success_table(const std::string& task, const std::string& policy,
                          const std::vector<TrialResult>& trials) {
  std::ostringstream s;
  char line[160];
  s << "task " << task << ", policy " << policy << "\n";
  std::string carried = "object";  // the task's object, by name where the task is known
  try {
    carried = carried_object(parse_task(task));
  } catch (const std::invalid_argument&) {
  }
  std::snprintf(line, sizeof line, "%5s %12s %-13s %9s  %s\n", "trial", "layout seed", "outcome",
                "time [s]", "verdict");
  s << line;
  for (const auto& t : trials) {
    std::snprintf(line, sizeof line, "%5d %12llu %-13s %9.2f  ", t.index,
                  static_cast<unsigned long long>(t.layout_seed), to_text(t.end).c_str(),
                  t.duration_s);
    s << line << t.verdict;
    if (std::isfinite(t.object_rise_max_m)) {
      std::snprintf(line, sizeof line, "; rose at most %.3f m", t.object_rise_max_m);
      s << line;
    }
    if (std::isfinite(t.base_travel_max_m)) {
      std::snprintf(line, sizeof line, "; walked %.2f m, turned %.2f rad", t.base_travel_max_m,
                    t.base_turn_max_rad);
      s << line;
      if (std::isfinite(t.base_turn_toward_object_max_rad)) {
        std::snprintf(line, sizeof line, " (%.2f towards the %s)",
                      t.base_turn_toward_object_max_rad, carried.c_str());
        s << line;
      }
      std::snprintf(line, sizeof line, ", pelvis down to %.3f m", t.base_height_min_m);
      s << line;
    }
    if (std::isfinite(t.body_scene_first_touch_s)) {
      std::snprintf(line, sizeof line, "; trunk or legs hit the fixed scene at %.1f s",
                    t.body_scene_first_touch_s);
      s << line;
      const auto where = [](const std::string& body, const std::string& geom) {
        return body.empty() ? std::string() : " (" + body + " on " + geom + ")";
      };
      s << where(t.body_scene_first_touch_robot_body, t.body_scene_first_touch_scene_geom);
      std::snprintf(line, sizeof line, ", up to %.0f N", t.body_scene_force_max_n);
      s << line << where(t.body_scene_force_max_robot_body, t.body_scene_force_max_scene_geom);
    }
    if (t.arms_scene_force_max_n > 0) {
      std::snprintf(line, sizeof line, "; arms or hands on the fixed scene up to %.0f N",
                    t.arms_scene_force_max_n);
      s << line;
    }
    if (t.sim_lag_given_up_s > 0) {
      std::snprintf(line, sizeof line, "; the simulator fell %.2f s behind real time",
                    t.sim_lag_given_up_s);
      s << line;
    }
    if (!t.policy_end.empty()) s << " [policy: " << t.policy_end << "]";
    s << "\n";
  }
  const TrialCounts c = count_trials(trials);
  const SuccessInterval w = wilson_interval(c.successes, c.trials);
  if (c.trials == 0) {
    s << "success: no trial finished\n";
  } else {
    std::snprintf(line, sizeof line, "success: %d / %d = %.0f %% (95 %% interval %.0f-%.0f %%)\n",
                  c.successes, c.trials, 100 * w.rate, 100 * w.low, 100 * w.high);
    s << line;
  }
  return s.str();
}

}  // namespace omnidp::sim::tasks
