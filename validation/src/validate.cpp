#include "omnidp/validation/validate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/frame_alignment.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::validation {

const char* to_string(Severity s) { return s == Severity::kError ? "error" : "warning"; }

const std::vector<Rule>& rules() {
  static const std::vector<Rule> all = {
      {"file.open", Severity::kError, "the file opens as HDF5 (not corrupt or truncated)"},
      {"contract", Severity::kError, "paths, shapes, dtypes and attributes of docs/format.md"},
      {"status.recovered", Severity::kWarning,
       "status is \"complete\", not recovered after a crash"},
      {"label.missing", Severity::kWarning, "success is labelled (1 or 0)"},
      {"frames.empty", Severity::kError, "at least one LiDAR frame"},
      {"proprio.empty", Severity::kError, "at least one joint-state sample"},
      {"command.empty", Severity::kWarning, "at least one command (someone drove the robot)"},
      {"time.order", Severity::kError,
       "frame times strictly increase; raw stream times never decrease"},
      {"time.duplicate", Severity::kWarning, "raw stream times strictly increase"},
      {"frames.rate", Severity::kWarning, "median frame rate within 50 % of the nominal 10 Hz"},
      {"frames.gap", Severity::kWarning, "no frame interval over 1.5x the nominal period"},
      {"proprio.gap", Severity::kWarning, "no joint-state gap over 10 ms"},
      {"values.finite", Severity::kError,
       "every stored number is finite (but NaN where never heard or commanded: hand joints, the "
       "loco height)"},
      {"hands.unheard", Severity::kWarning,
       "both Dex3 hands heard in every joint-state row (a hand not heard is NaN)"},
      {"points.count", Severity::kError, "exactly 4096 points per frame"},
      {"points.radius", Severity::kError, "every point finite and within the crop radius"},
      {"joints.names", Severity::kError, "joint names and order are the G1's (robot/urdf)"},
      {"qpos.limits", Severity::kWarning, "measured joints within the URDF limits (+- tolerance)"},
      {"action.limits", Severity::kError, "joint targets within the URDF limits (+- tolerance)"},
      {"align.qpos", Severity::kError, "qpos at frame time equals raw q interpolated at that time"},
      {"qpos.gap", Severity::kWarning,
       "no frame in a joint-state silence over 100 ms (its qpos is NaN, exporters leave it out)"},
      {"align.action", Severity::kError,
       "action and loco_command equal the command in force at frame time"},
      {"action.weight", Severity::kWarning,
       "every frame's action was sent at full weight (rt/arm_sdk weight 1): ramps are not "
       "demonstrations"},
      {"sync.proprio", Severity::kWarning, "a joint-state sample within 20 ms of every frame"},
      {"dir.empty", Severity::kError, "the directory holds episodes"},
      {"dir.partial", Severity::kWarning,
       "no leftover .partial, .recovering or .compacting files (run omnidp recover)"},
      {"index.duplicate", Severity::kError, "each episode index once, matching the file name"},
      {"index.missing", Severity::kWarning, "episode indices 0..N without holes"},
  };
  return all;
}

namespace {
Severity severity_of(const std::string& id) {
  for (const Rule& r : rules())
    if (id == r.id) return r.severity;
  return Severity::kError;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// Collects findings of one file; after max_findings_per_rule of one rule, the rest are counted.
class Findings {
 public:
  Findings(std::vector<Finding>& out, std::string file, int max_per_rule)
      : out_(out), file_(std::move(file)), max_(max_per_rule) {}
  ~Findings() {
    for (auto& [rule, n] : extra_)
      if (n > 0)
        for (Finding& f : out_)
          if (f.rule == rule && f.file == file_) {
            f.message += " (and " + std::to_string(n) + " more)";
            break;
          }
  }
  void add(const std::string& rule, const std::string& where, int64_t row,
           const std::string& message) {
    if (count_[rule]++ >= max_) {
      ++extra_[rule];
      return;
    }
    out_.push_back({rule, severity_of(rule), file_, where, row, message});
  }

 private:
  std::vector<Finding>& out_;
  std::string file_;
  int max_;
  std::map<std::string, int> count_, extra_;
};

void check_times(Findings& f, const std::vector<int64_t>& t, const std::string& where,
                 bool strict) {
  for (size_t i = 1; i < t.size(); ++i) {
    if (t[i] < t[i - 1] || (strict && t[i] == t[i - 1]))
      f.add("time.order", where, static_cast<int64_t>(i),
            "time " + std::to_string(t[i]) + " ns " +
                (t[i] == t[i - 1] ? "repeats" : "goes back from") + " " + std::to_string(t[i - 1]) +
                " ns");
    else if (!strict && t[i] == t[i - 1])
      f.add("time.duplicate", where, static_cast<int64_t>(i),
            "time " + std::to_string(t[i]) + " ns repeats");
  }
}

// Columns [nan_first, nan_last] may hold NaN, which means "never heard / never commanded" (a
// Dex3 hand that sends no state, the loco height): not an error there, but `nan_rows` counts the
// rows with one. Infinities are errors everywhere.
// NaN is allowed in columns nan_first..nan_last (rows with one are counted in nan_rows), and in
// every column of the rows where nan_row[row] is set (frames without a measured joint state).
void check_finite(Findings& f, const dataset::EpisodeReader& r, const std::string& path,
                  int64_t rows, int nan_first = -1, int nan_last = -1, int64_t* nan_rows = nullptr,
                  const std::vector<bool>* nan_row = nullptr) {
  if (rows == 0) return;
  const auto shape = r.shape(path);
  const size_t width = shape.size() > 1 ? shape[1] : 1;
  constexpr int64_t kBlock = 4096;
  for (int64_t first = 0; first < rows; first += kBlock) {
    const int64_t n = std::min(kBlock, rows - first);
    const auto v = r.read_doubles(path, first, n);
    int64_t last_nan_row = -1;
    for (size_t i = 0; i < v.size(); ++i) {
      const int column = static_cast<int>(i % width);
      const int64_t row = first + static_cast<int64_t>(i / width);
      if (nan_row && (*nan_row)[row] && std::isnan(v[i])) continue;
      const bool allowed = column >= nan_first && column <= nan_last && std::isnan(v[i]);
      if (allowed && nan_rows && static_cast<int64_t>(i / width) != last_nan_row) {
        last_nan_row = static_cast<int64_t>(i / width);
        ++*nan_rows;
      }
      if (!std::isfinite(v[i]) && !allowed) {
        f.add("values.finite", path, first + static_cast<int64_t>(i / width),
              "non-finite value in column " + std::to_string(i % width));
        return;  // one per dataset is enough
      }
    }
  }
}

// later − earlier [ns], saturated: times from a damaged file may lie anywhere in int64.
int64_t span_ns(int64_t later, int64_t earlier) {
  int64_t d;
  if (__builtin_sub_overflow(later, earlier, &d)) return later > earlier ? INT64_MAX : INT64_MIN;
  return d;
}

double median_interval(const std::vector<int64_t>& t) {
  if (t.size() < 2) return 0;
  std::vector<int64_t> d(t.size() - 1);
  for (size_t i = 1; i < t.size(); ++i) d[i - 1] = span_ns(t[i], t[i - 1]);
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return static_cast<double>(d[d.size() / 2]);
}

// Frames whose action the robot applied only in part (the arm_sdk weight ramping in or out):
// one finding per run of such frames, naming its rows and weights.
void check_action_weight(const dataset::EpisodeReader& r, const EpisodeReport& rep, Findings& f) {
  if (rep.frames == 0 || !r.has_dataset(dataset::path::kActionWeight))
    return;  // older files: not recorded
  const auto w = r.read_doubles(dataset::path::kActionWeight, 0, rep.frames);
  for (int64_t k = 0; k < rep.frames;) {
    if (!(w[k] < 1.0)) {  // 1, or NaN (nothing sent yet: the action is the measured pose)
      ++k;
      continue;
    }
    int64_t end = k;
    double lo = w[k], hi = w[k];
    while (end < rep.frames && w[end] < 1.0) {
      lo = std::min(lo, w[end]);
      hi = std::max(hi, w[end]);
      ++end;
    }
    const std::string where = k == 0              ? "at the start"
                              : end == rep.frames ? "at the end"
                                                  : "in the middle";
    f.add("action.weight", dataset::path::kActionWeight, k,
          std::to_string(end - k) + " frame(s) " + where + " (rows " + std::to_string(k) + "-" +
              std::to_string(end - 1) + ") sent at weight " + fmt("%.2f", lo) + ".." +
              fmt("%.2f", hi) +
              " < 1: the robot applied the action only in part (a take-over or hand-back ramp)");
    k = end;
  }
}

// The four streams' times: order, rates, gaps, and each frame's nearest joint state.
void check_stream_times(const ValidateOptions& o, const std::vector<int64_t>& ft,
                        const std::vector<int64_t>& pt, const std::vector<int64_t>& ct,
                        const std::vector<int64_t>& tt, EpisodeReport& rep, Findings& f) {
  check_times(f, ft, dataset::path::kFrameTime, true);
  check_times(f, pt, dataset::path::kProprioTime, false);
  check_times(f, ct, dataset::path::kCommandTime, false);
  check_times(f, tt, dataset::path::kTeleopTime, false);

  const double nominal_ns = 1e9 / o.nominal_frame_hz;
  if (ft.size() >= 2) {
    rep.duration_s = static_cast<double>(span_ns(ft.back(), ft.front())) * 1e-9;
    const double med = median_interval(ft);
    rep.frame_hz = med > 0 ? 1e9 / med : 0;
    if (rep.frame_hz < 0.5 * o.nominal_frame_hz || rep.frame_hz > 1.5 * o.nominal_frame_hz)
      f.add("frames.rate", dataset::path::kFrameTime, -1,
            "median frame rate " + fmt("%.2f", rep.frame_hz) + " Hz, expected about " +
                fmt("%.0f", o.nominal_frame_hz) + " Hz");
    for (size_t i = 1; i < ft.size(); ++i)
      if (static_cast<double>(span_ns(ft[i], ft[i - 1])) > o.frame_gap_factor * nominal_ns)
        f.add("frames.gap", dataset::path::kFrameTime, static_cast<int64_t>(i),
              "frame gap of " + fmt("%.3f", static_cast<double>(span_ns(ft[i], ft[i - 1])) * 1e-9) +
                  " s (nominal " + fmt("%.3f", nominal_ns * 1e-9) + " s)");
  }
  if (pt.size() >= 2) {
    rep.proprio_hz = (pt.size() - 1) /
                     std::max(1e-9, static_cast<double>(span_ns(pt.back(), pt.front())) * 1e-9);
    for (size_t i = 1; i < pt.size(); ++i)
      if (span_ns(pt[i], pt[i - 1]) > o.proprio_gap_ns)
        f.add("proprio.gap", dataset::path::kProprioTime, static_cast<int64_t>(i),
              "joint-state gap of " +
                  fmt("%.1f", static_cast<double>(span_ns(pt[i], pt[i - 1])) * 1e-6) + " ms");
    double max_err = 0;
    for (size_t k = 0; k < ft.size(); ++k) {
      const auto it = std::lower_bound(pt.begin(), pt.end(), ft[k]);
      int64_t err = INT64_MAX;
      if (it != pt.end()) err = span_ns(*it, ft[k]);
      if (it != pt.begin()) err = std::min(err, span_ns(ft[k], *(it - 1)));
      max_err = std::max(max_err, static_cast<double>(err));
      if (err > o.sync_tolerance_ns)
        f.add("sync.proprio", dataset::path::kQpos, static_cast<int64_t>(k),
              "nearest joint-state sample is " + fmt("%.1f", err * 1e-6) + " ms away");
    }
    rep.max_sync_error_ms = max_err * 1e-6;
  }
}

// Finite values in every numeric dataset; hands not heard (NaN) and frames without a joint
// state nearby (`unmeasured`: qpos NaN by the writer's rule) are said once, not as errors.
void check_finite_values(const dataset::EpisodeReader& r, const std::vector<bool>& unmeasured,
                         EpisodeReport& rep, Findings& f) {
  // Hands not heard are NaN (joints 29..42; action and targets columns 14..27): said once.
  constexpr int kHand0 = g1::kFirstLeftHand, kHandAction0 = g1::kNumArmTargets;
  int64_t unheard_frames = 0, unheard_rows = 0;
  check_finite(f, r, dataset::path::kQpos, rep.frames, kHand0, dataset::kNumJoints - 1,
               &unheard_frames, &unmeasured);
  check_finite(f, r, dataset::path::kAction, rep.frames, kHandAction0, dataset::kNumActions - 1,
               nullptr, &unmeasured);
  check_finite(f, r, dataset::path::kLocoCommand, rep.frames, 3, 3);
  check_finite(f, r, dataset::path::kProprioQ, rep.proprio, kHand0, dataset::kNumJoints - 1,
               &unheard_rows);
  for (const char* p : {dataset::path::kProprioDq, dataset::path::kProprioTau})
    check_finite(f, r, p, rep.proprio, kHand0, dataset::kNumJoints - 1);
  for (const char* p : {dataset::path::kProprioImuQuat, dataset::path::kProprioImuGyro,
                        dataset::path::kProprioImuAcc})
    check_finite(f, r, p, rep.proprio);
  check_finite(f, r, dataset::path::kCommandTarget, rep.commands, kHandAction0,
               dataset::kNumActions - 1);
  check_finite(f, r, dataset::path::kCommandLoco, rep.commands, 3, 3);
  if (unheard_rows > 0 || unheard_frames > 0)
    f.add("hands.unheard", dataset::path::kProprioQ, -1,
          std::to_string(unheard_rows) + " of " + std::to_string(rep.proprio) +
              " joint-state rows and " + std::to_string(unheard_frames) + " of " +
              std::to_string(rep.frames) +
              " frames have a Dex3 hand not heard (its joints NaN: no rt/dex3/*/state)");
  for (const char* p : {dataset::path::kTeleopHeadPose, dataset::path::kTeleopLeftWrist,
                        dataset::path::kTeleopRightWrist, dataset::path::kTeleopIkSolution})
    check_finite(f, r, p, rep.teleop);
}

// Every frame holds points_per_frame points, each finite and within the crop radius.
void check_points(const dataset::EpisodeReader& r, const EpisodeReport& rep, Findings& f) {
  const auto& a = r.attributes();
  const auto cloud_shape = r.shape(dataset::path::kPointCloud);
  if (a.points_per_frame != dataset::kDefaultPointsPerFrame || cloud_shape.size() != 3 ||
      cloud_shape[1] != static_cast<uint64_t>(dataset::kDefaultPointsPerFrame))
    f.add("points.count", dataset::path::kPointCloud, -1,
          std::to_string(cloud_shape.size() == 3 ? cloud_shape[1] : 0) +
              " points per frame (attribute " + std::to_string(a.points_per_frame) +
              "), expected " + std::to_string(dataset::kDefaultPointsPerFrame));
  {
    const float radius = static_cast<float>(a.crop_radius_m) * (1 + 1e-6f) + 1e-6f;
    const float r2 = radius * radius;
    std::vector<float> xyz(static_cast<size_t>(a.points_per_frame) * 3);
    for (int64_t k = 0; k < rep.frames; ++k) {
      r.read_points(k, xyz);
      for (size_t i = 0; i < xyz.size(); i += 3) {
        const float x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
        if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) ||
            x * x + y * y + z * z > r2) {
          f.add("points.radius", dataset::path::kPointCloud, k,
                "point " + std::to_string(i / 3) + " at (" + fmt("%.3f", x) + ", " +
                    fmt("%.3f", y) + ", " + fmt("%.3f", z) + ") is non-finite or beyond " +
                    fmt("%g", a.crop_radius_m) + " m");
          break;
        }
      }
    }
  }
}

// The frame-aligned rows: qpos and action within the joint limits, and equal to the raw streams
// recomputed the way the writer defines them (qpos interpolated, NaN across a silence; action
// the command in force, or the measured pose before the first command).
void check_frame_rows(const dataset::EpisodeReader& r, const ValidateOptions& o,
                      const std::vector<int64_t>& ft, const std::vector<int64_t>& pt,
                      const std::vector<int64_t>& ct,
                      const std::vector<dataset::InterpolationBracket>& brackets,
                      const std::vector<bool>& unmeasured, const EpisodeReport& rep, Findings& f) {
  // Joint names and limits.
  const auto& model = robot::RobotModel::g1();
  const auto expected = model.joint_names();
  const bool names_ok = r.joint_names() == expected;
  if (!names_ok)
    f.add("joints.names", dataset::path::kJointNames, -1,
          "joint names or order differ from the G1 model; limits not checked");
  const double tol = o.limit_tolerance_rad;
  auto beyond = [&](int joint, double v) {
    const auto& j = model.joints()[joint];
    return v < j.lower - tol || v > j.upper + tol;
  };
  auto limit_message = [&](int joint, double v) {
    const auto& j = model.joints()[joint];
    return j.name + " = " + fmt("%.4f", v) + " rad, limits [" + fmt("%.4f", j.lower) + ", " +
           fmt("%.4f", j.upper) + "]";
  };

  // Frame-aligned rows against the raw streams, recomputed the way the writer defines them.
  if (rep.frames > 0) {
    dataset::RowBlocks qpos(r, dataset::path::kQpos, rep.frames);
    dataset::RowBlocks action(r, dataset::path::kAction, rep.frames);
    dataset::RowBlocks loco(r, dataset::path::kLocoCommand, rep.frames);
    dataset::RowBlocks raw_q(r, dataset::path::kProprioQ, rep.proprio);
    dataset::RowBlocks target(r, dataset::path::kCommandTarget, rep.commands);
    dataset::RowBlocks raw_loco(r, dataset::path::kCommandLoco, rep.commands);
    const auto unbounded =
        dataset::interpolation_brackets(pt, ft);  // files written before the gap rule
    const auto latest = dataset::latest_at_or_before(ct, ft);
    int64_t run_first = -1, old_rule = 0;  // the current run of unmeasured frames
    auto end_run = [&](int64_t end) {
      if (run_first < 0) return;
      const int64_t i = unbounded[run_first].i0, j = unbounded[end - 1].i1;
      const double silence_ms = (i >= 0 ? static_cast<double>(span_ns(pt[j], pt[i])) : 0.0) * 1e-6;
      std::string what =
          j > i ? "lie in a joint-state silence of " + fmt("%.0f", silence_ms) + " ms"
                : (ft[run_first] < pt.front() ? "lie over 100 ms before the first joint state"
                                              : "lie over 100 ms after the last joint state");
      f.add("qpos.gap", dataset::path::kQpos, run_first,
            std::to_string(end - run_first) + " frame(s) (rows " + std::to_string(run_first) + "-" +
                std::to_string(end - 1) + ") " + what +
                (old_rule > 0 ? ": interpolated across it (written before this rule; now NaN), "
                                "exporters leave them out"
                              : ": qpos NaN, exporters leave them out"));
      run_first = -1;
      old_rule = 0;
    };
    for (int64_t k = 0; k < rep.frames; ++k) {
      const double* q = qpos.row(k);
      const double* act = action.row(k);
      const double* l = loco.row(k);
      if (names_ok) {
        for (int j = 0; j < dataset::kNumJoints; ++j)
          if (std::isfinite(q[j]) && beyond(j, q[j])) {
            f.add("qpos.limits", dataset::path::kQpos, k, limit_message(j, q[j]));
            break;
          }
        for (int i = 0; i < dataset::kNumActions; ++i)
          if (std::isfinite(act[i]) && beyond(dataset::kFirstActionJoint + i, act[i])) {
            f.add("action.limits", dataset::path::kAction, k,
                  limit_message(dataset::kFirstActionJoint + i, act[i]));
            break;
          }
      }
      std::array<double, dataset::kNumJoints> q_expected{};
      const auto& b = brackets[k];
      if (unmeasured[k]) {
        if (run_first < 0) run_first = k;
        // NaN, the rule; or, in a file written before it, interpolated across the silence.
        const auto& u = unbounded[k];
        const double* r0 = raw_q.row(u.i0);
        const std::vector<double> q0(r0, r0 + dataset::kNumJoints);
        const double* q1 = raw_q.row(u.i1);
        bool all_nan = true, interpolated = true;
        for (int j = 0; j < dataset::kNumJoints; ++j) {
          all_nan &= std::isnan(q[j]);
          const double e = (1.0 - u.w) * q0[j] + u.w * q1[j];
          interpolated &=
              std::abs(q[j] - e) <= o.alignment_tolerance || (std::isnan(q[j]) && std::isnan(e));
        }
        if (interpolated && !all_nan) ++old_rule;
        if (!all_nan && !interpolated)
          f.add("align.qpos", dataset::path::kQpos, k,
                "no joint state within 100 ms of this frame: qpos must be NaN (or, in older files, "
                "interpolated)");
      } else {
        end_run(k);
      }
      if (b.i0 >= 0) {
        const double* r0 = raw_q.row(b.i0);
        const std::vector<double> q0(r0,
                                     r0 + dataset::kNumJoints);  // before row(i1) may load over it
        const double* q1 = raw_q.row(b.i1);
        for (int j = 0; j < dataset::kNumJoints; ++j) {
          q_expected[j] = (1.0 - b.w) * q0[j] + b.w * q1[j];
          if (std::abs(q[j] - q_expected[j]) > o.alignment_tolerance) {
            f.add("align.qpos", dataset::path::kQpos, k,
                  "joint " + std::to_string(j) + " is " + fmt("%.6f", q[j]) +
                      ", the raw stream gives " + fmt("%.6f", q_expected[j]) + " at frame time");
            break;
          }
        }
      }
      if (latest[k] >= 0) {
        const double* a_exp = target.row(latest[k]);
        const double* l_exp = raw_loco.row(latest[k]);
        bool ok = true;
        for (int i = 0; i < dataset::kNumActions && ok; ++i)
          ok = act[i] == a_exp[i] || (std::isnan(act[i]) && std::isnan(a_exp[i]));
        for (int i = 0; i < dataset::kLocoDim && ok; ++i)
          ok = l[i] == l_exp[i] || (std::isnan(l[i]) && std::isnan(l_exp[i]));
        if (!ok)
          f.add("align.action", dataset::path::kAction, k,
                "differs from /raw/command row " + std::to_string(latest[k]) +
                    " (the command in force at frame time)");
      } else if (b.i0 >= 0) {
        bool ok = true;
        for (int i = 0; i < dataset::kNumActions && ok; ++i)
          ok = std::abs(act[i] - q_expected[dataset::kFirstActionJoint + i]) <=
                   o.alignment_tolerance ||
               (std::isnan(act[i]) && std::isnan(q_expected[dataset::kFirstActionJoint + i]));
        for (int i = 0; i < dataset::kLocoDim && ok; ++i)
          ok = l[i] == 0.0 || (i == 3 && std::isnan(l[i]));
        if (!ok)
          f.add("align.action", dataset::path::kAction, k,
                "before the first command the action must be the measured pose and loco_command "
                "zero (height NaN)");
      }
    }
    end_run(rep.frames);
  }
}

void check_episode(const dataset::EpisodeReader& r, const ValidateOptions& o, EpisodeReport& rep,
                   Findings& f) {
  using dataset::Stream;
  const auto& a = r.attributes();
  rep.status = a.status;
  rep.success = a.success;
  if (a.status == "recovered")
    f.add("status.recovered", "/@status", -1,
          "recovered after a crash: the end of the session may be missing");
  if (a.success == -1) f.add("label.missing", "/@success", -1, "not labelled (success = -1)");

  const auto& ft = r.frame_times();
  const auto pt = r.stream_times(Stream::kProprio);
  const auto ct = r.stream_times(Stream::kCommand);
  const auto tt = r.stream_times(Stream::kTeleop);
  rep.frames = r.num_frames();
  rep.proprio = static_cast<int64_t>(pt.size());
  rep.commands = static_cast<int64_t>(ct.size());
  rep.teleop = static_cast<int64_t>(tt.size());
  if (rep.frames == 0) f.add("frames.empty", dataset::path::kFrameTime, -1, "no LiDAR frames");
  if (pt.empty()) f.add("proprio.empty", dataset::path::kProprioTime, -1, "no joint-state samples");
  if (ct.empty())
    f.add("command.empty", dataset::path::kCommandTime, -1,
          "no commands: nobody drove the robot, /action holds the measured pose");

  check_stream_times(o, ft, pt, ct, tt, rep, f);
  // Frames with no joint state within kMaxQposGapNs around them: qpos NaN by the writer's rule.
  const auto brackets = dataset::interpolation_brackets(pt, ft, dataset::kMaxQposGapNs);
  std::vector<bool> unmeasured(ft.size(), false);
  if (!pt.empty())
    for (size_t k = 0; k < ft.size(); ++k) unmeasured[k] = brackets[k].i0 < 0;
  check_finite_values(r, unmeasured, rep, f);
  check_points(r, rep, f);
  check_frame_rows(r, o, ft, pt, ct, brackets, unmeasured, rep, f);
  check_action_weight(r, rep, f);
  if (rep.teleop > 0) {
    const auto ok = r.read_doubles(dataset::path::kTeleopIkOk, 0, rep.teleop);
    double n = 0;
    for (double v : ok) n += v;
    rep.ik_ok_fraction = n / rep.teleop;
  }
}
}  // namespace

std::string Finding::line() const {
  std::string s = file + ": ";
  if (!where.empty())
    s += where + (row >= 0 ? " row " + std::to_string(row) : std::string()) + ": ";
  return s + message + " [" + rule + "]";
}

int EpisodeReport::errors() const {
  return static_cast<int>(std::count_if(findings.begin(), findings.end(), [](const Finding& f) {
    return f.severity == Severity::kError;
  }));
}
int EpisodeReport::warnings() const { return static_cast<int>(findings.size()) - errors(); }

int DatasetReport::errors() const {
  int n = 0;
  for (const auto& e : episodes) n += e.errors();
  for (const auto& f : findings) n += f.severity == Severity::kError;
  return n;
}
int DatasetReport::warnings() const {
  int n = 0;
  for (const auto& e : episodes) n += e.warnings();
  for (const auto& f : findings) n += f.severity == Severity::kWarning;
  return n;
}

EpisodeReport validate_episode(const std::filesystem::path& file, const ValidateOptions& o) {
  EpisodeReport rep;
  rep.file = file;
  Findings f(rep.findings, file.filename().string(), std::max(1, o.max_findings_per_rule));
  std::optional<dataset::EpisodeReader> reader;
  auto without_file_name = [&](std::string m) {  // the finding names the file already
    const std::string prefix = file.filename().string() + ": ";
    return m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : m;
  };
  try {
    reader.emplace(file);
  } catch (const dataset::FormatError& e) {
    f.add("contract", "", -1, without_file_name(e.what()));
    return rep;
  } catch (const std::exception& e) {
    f.add("file.open", "", -1, without_file_name(e.what()));
    return rep;
  }
  rep.readable = true;
  try {
    check_episode(*reader, o, rep, f);
  } catch (const std::exception& e) {  // a chunk that fails to decode half-way, ...
    f.add("file.open", "", -1, std::string("reading failed: ") + e.what());
  }
  return rep;
}

DatasetReport validate_path(const std::filesystem::path& path, const ValidateOptions& o,
                            void (*progress)(int, int, const std::string&)) {
  DatasetReport rep;
  rep.path = path;
  std::error_code ec;
  if (!std::filesystem::is_directory(path, ec)) {
    if (!std::filesystem::exists(path, ec)) {
      rep.findings.push_back(
          {"file.open", Severity::kError, path.string(), "", -1, "no such file or directory"});
      return rep;
    }
    rep.episodes.push_back(validate_episode(path, o));
    return rep;
  }
  std::vector<std::filesystem::path> files;
  std::vector<std::string> partials, temporaries;
  for (const auto& e : std::filesystem::directory_iterator(path, ec)) {
    const std::string name = e.path().filename().string();
    if (dataset::is_partial_file_name(name))
      partials.push_back(name);
    else if (dataset::temporary_file_index(name))
      temporaries.push_back(name);
    else if (dataset::parse_episode_index(name))
      files.push_back(e.path());
  }
  std::sort(temporaries.begin(), temporaries.end());
  std::sort(files.begin(), files.end());
  std::sort(partials.begin(), partials.end());
  const std::string dir =
      path.filename().empty() ? path.parent_path().filename().string() : path.filename().string();
  for (const auto& p : partials)
    rep.findings.push_back(
        {"dir.partial", Severity::kWarning, dir, p, -1,
         "leftover partial episode (a recorder was killed): run omnidp recover " + path.string()});
  for (const auto& p : temporaries)
    rep.findings.push_back(
        {"dir.partial", Severity::kWarning, dir, p, -1,
         "incomplete copy left by an interrupted recovery or finalize (the .partial is "
         "kept): run omnidp recover " +
             path.string()});
  if (files.empty())
    rep.findings.push_back(
        {"dir.empty", Severity::kError, dir, "", -1, "no episode_NNNNNN.h5 files"});
  std::map<int, std::vector<std::string>> by_index;
  for (size_t i = 0; i < files.size(); ++i) {
    if (progress)
      progress(static_cast<int>(i), static_cast<int>(files.size()), files[i].filename().string());
    rep.episodes.push_back(validate_episode(files[i], o));
    const std::string name = files[i].filename().string();
    const int from_name = *dataset::parse_episode_index(name);
    by_index[from_name].push_back(name);
    if (rep.episodes.back().readable) {
      try {
        const dataset::EpisodeReader r(files[i]);
        const int attr = r.attributes().episode_index;
        if (attr != from_name)
          rep.findings.push_back({"index.duplicate", Severity::kError, name, "/@episode_index", -1,
                                  "episode_index is " + std::to_string(attr) +
                                      " but the file name says " + std::to_string(from_name)});
      } catch (const std::exception&) {
      }
    }
  }
  if (progress) progress(static_cast<int>(files.size()), static_cast<int>(files.size()), "");
  if (!by_index.empty()) {
    std::vector<int> missing;
    for (int i = 0; i <= by_index.rbegin()->first; ++i)
      if (!by_index.count(i) &&
          std::none_of(partials.begin(), partials.end(),
                       [&](const std::string& p) { return dataset::parse_episode_index(p) == i; }))
        missing.push_back(i);
    if (!missing.empty()) {
      std::string list;
      for (size_t i = 0; i < missing.size() && i < 10; ++i)
        list += (i ? ", " : "") + std::to_string(missing[i]);
      if (missing.size() > 10) list += ", ... (" + std::to_string(missing.size()) + " in all)";
      rep.findings.push_back(
          {"index.missing", Severity::kWarning, dir, "", -1,
           "episode indices missing: " + list + " (deleted or discarded episodes?)"});
    }
  }
  return rep;
}

std::string to_json(const DatasetReport& rep) {
  using nlohmann::json;
  auto finding = [](const Finding& f) {
    return json{{"rule", f.rule}, {"severity", to_string(f.severity)},
                {"file", f.file}, {"where", f.where},
                {"row", f.row},   {"message", f.message}};
  };
  json episodes = json::array();
  for (const auto& e : rep.episodes) {
    json fs = json::array();
    for (const auto& f : e.findings) fs.push_back(finding(f));
    episodes.push_back({{"file", e.file.string()},
                        {"ok", e.ok()},
                        {"errors", e.errors()},
                        {"warnings", e.warnings()},
                        {"frames", e.frames},
                        {"proprio", e.proprio},
                        {"commands", e.commands},
                        {"teleop", e.teleop},
                        {"duration_s", e.duration_s},
                        {"frame_hz", e.frame_hz},
                        {"proprio_hz", e.proprio_hz},
                        {"max_sync_error_ms", e.max_sync_error_ms},
                        {"ik_ok_fraction", e.ik_ok_fraction},
                        {"success", e.success},
                        {"status", e.status},
                        {"findings", fs}});
  }
  json fs = json::array();
  for (const auto& f : rep.findings) fs.push_back(finding(f));
  json j = {{"path", rep.path.string()},
            {"errors", rep.errors()},
            {"warnings", rep.warnings()},
            {"episodes", episodes},
            {"findings", fs}};
  return j.dump(2);
}

}  // namespace omnidp::validation
