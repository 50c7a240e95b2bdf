#include "omnidp/replay/replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/pacer.hpp"

namespace omnidp::replay {

void Timeline::at(int64_t t, std::array<double, robot::kNumUpperBody>& q_out,
                  robot::LocoCommand& loco_out) const {
  const auto it = std::upper_bound(t_ns.begin(), t_ns.end(), t);
  if (it == t_ns.begin()) {
    q_out = q.front();
    loco_out = loco.front();
    return;
  }
  const size_t i1 = static_cast<size_t>(it - t_ns.begin());
  const size_t i0 = i1 - 1;
  loco_out = loco[i0];
  if (i1 >= t_ns.size()) {
    q_out = q.back();
    return;
  }
  const double w = static_cast<double>(t - t_ns[i0]) /
                   static_cast<double>(std::max<int64_t>(1, t_ns[i1] - t_ns[i0]));
  for (int j = 0; j < robot::kNumUpperBody; ++j) q_out[j] = (1 - w) * q[i0][j] + w * q[i1][j];
}

Timeline load_timeline(const std::filesystem::path& episode, ReplaySource source, double from_s,
                       double to_s) {
  const dataset::EpisodeReader r(episode);
  const int64_t start = r.attributes().start_time_ns;
  const std::string name = episode.filename().string();
  std::vector<int64_t> t;
  std::vector<double> q, l;
  if (source == ReplaySource::kRawCommand) {
    t = r.stream_times(dataset::Stream::kCommand);
    if (t.empty())
      throw std::runtime_error(name +
                               ": /raw/command is empty: nothing to replay (try --source action)");
    q = r.read_doubles(dataset::path::kCommandTarget, 0, static_cast<int64_t>(t.size()));
    l = r.read_doubles(dataset::path::kCommandLoco, 0, static_cast<int64_t>(t.size()));
  } else {
    t = r.frame_times();
    if (t.empty()) throw std::runtime_error(name + ": no frames: nothing to replay");
    q = r.read_doubles(dataset::path::kAction, 0, r.num_frames());
    l = r.read_doubles(dataset::path::kLocoCommand, 0, r.num_frames());
  }
  const int64_t from = start + static_cast<int64_t>(from_s * 1e9);
  const int64_t to = to_s > 0 ? start + static_cast<int64_t>(to_s * 1e9) : INT64_MAX;
  Timeline tl;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] < from || t[i] > to) continue;
    if (!tl.t_ns.empty() && t[i] - start <= tl.t_ns.back())
      continue;  // keep times strictly increasing
    tl.t_ns.push_back(t[i] - start);
    std::array<double, robot::kNumUpperBody> row{};
    std::copy_n(&q[i * robot::kNumUpperBody], robot::kNumUpperBody, row.begin());
    tl.q.push_back(row);
    const int L = dataset::kLocoDim;
    tl.loco.push_back({l[i * L], l[i * L + 1], l[i * L + 2], l[i * L + 3]});
  }
  if (tl.t_ns.empty())
    throw std::runtime_error(name + ": nothing between " + std::to_string(from_s) + " s and " +
                             (to_s > 0 ? std::to_string(to_s) : std::string("the end")));
  for (const auto& row : tl.q)
    for (double v : row)
      if (!std::isfinite(v))
        throw std::runtime_error(name + ": non-finite targets: refusing to replay");
  // A NaN height is one never commanded (the robot kept its own): replayed as "leave it".
  for (const auto& row : tl.loco)
    if (!std::isfinite(row.vx) || !std::isfinite(row.vy) || !std::isfinite(row.dyaw) ||
        std::isinf(row.height))
      throw std::runtime_error(name + ": non-finite locomotion commands: refusing to replay");
  return tl;
}

void ReplayOptions::validate() const {
  filter.validate();
  if (!(speed > 0 && speed <= 10))
    throw std::invalid_argument("replay: speed must be within (0, 10]");
  if (!(rate_hz >= 10 && rate_hz <= 1000))
    throw std::invalid_argument("replay: rate_hz must be within 10..1000");
  if (!(max_tracking_error_rad > 0))
    throw std::invalid_argument("replay: max_tracking_error_rad must be > 0");
  if (stale_after_ns <= 0) throw std::invalid_argument("replay: stale_after_ns must be > 0");
  try {
    gains.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("replay: ") + e.what());
  }
}

ReplayReport run_replay(robot::RobotLink& link, const Timeline& tl, const ReplayOptions& o,
                        const std::atomic<bool>& stop) {
  const int64_t t0 = tl.t_ns.front();
  return run_targets(
      link,
      [&tl, t0](int64_t play_ns, const robot::RobotState&,
                std::array<double, robot::kNumUpperBody>& q, robot::LocoCommand& loco,
                std::string&) {
        const int64_t t = t0 + play_ns;
        if (t > tl.duration_ns()) return SourceStatus::kFinished;
        tl.at(t, q, loco);
        return SourceStatus::kPlay;
      },
      o, stop);
}

ReplayReport run_targets(robot::RobotLink& link, const TargetSource& source, const ReplayOptions& o,
                         const std::atomic<bool>& stop) {
  o.validate();
  const auto& model = robot::RobotModel::g1();
  robot::CommandFilter filter(model, o.filter);
  robot::KinematicsData kinematics;  // the gravity feed-forward's workspace
  ReplayReport rep;
  auto fresh_state = [&]() -> std::optional<robot::RobotState> {
    auto s = link.state();
    if (!s || omnidp::host_time_ns() - s->t_ns > o.stale_after_ns) return std::nullopt;
    return s;
  };
  std::optional<robot::RobotState> s = link.wait_for_state(o.robot_wait_s, o.stale_after_ns, stop);
  if (!s) {
    rep.abort_reason = "stopped before the robot answered";
    return rep;
  }
  // Another program commanding the arms would fight this one: stop if one shows up.
  robot::OtherWriterWatch other_writers;
  std::array<double, robot::kNumUpperBody> q_now{};
  for (int i = 0; i < robot::kNumUpperBody; ++i) q_now[i] = s->q[robot::kFirstUpperBodyJoint + i];
  filter.start(q_now, monotonic_ns());
  // Standing, no height commanded: every height the source gives after this is a command, the
  // first one too (robot::RobotLink::send), as a recording's heights are.
  if (o.send_loco) link.send(robot::LocoCommand{});

  robot::UpperBodyCommand desired;
  robot::set_gains(desired, o.gains);
  robot::LocoCommand loco;
  std::array<double, robot::kNumUpperBody> sum_sq{}, max_err{};
  uint64_t samples = 0;
  FixedRatePacer pacer(o.rate_hz);
  int64_t play_start = -1, error_since = -1, hold_until = -1;
  bool holding = false, ramping_down = false;
  robot::UpperBodyCommand out;
  robot::RobotState last_state = *s;
  for (;;) {
    const int64_t m = monotonic_ns();
    s = fresh_state();
    auto abort = [&](const std::string& why) {
      if (holding || ramping_down) return;
      rep.abort_reason = why;
      holding = true;
      // An abort during the ramp-in must not keep raising the blend weight while holding.
      if (filter.phase() == robot::FilterPhase::kRampUp) filter.freeze(m);
      hold_until = m + static_cast<int64_t>(o.hold_s * 1e9);
      // Hold where the arm is if we still hear it, else where it was told to be.
      // (a joint not heard, NaN: a hand that sends no state, where it was told to be).
      for (int i = 0; i < robot::kNumUpperBody; ++i) {
        const double q = s ? s->q[robot::kFirstUpperBodyJoint + i] : out.q[i];
        desired.q[i] = std::isfinite(q) ? q : out.q[i];
      }
      loco = {0, 0, 0, loco.height};
    };
    if (!s)
      abort("robot state stale (no rt/lowstate for " +
            std::to_string(o.stale_after_ns / 1'000'000) + " ms)");
    if (stop) abort("stopped (Ctrl-C)");
    if (const auto others = other_writers.poll(link, m); others && others->total() > 0)
      abort("another program is commanding the robot (" + others->describe() +
            "): stop it first (omnidp doctor lists them)");
    if (s) last_state = *s;
    if (!holding && !ramping_down) {
      if (filter.phase() == robot::FilterPhase::kActive && play_start < 0) play_start = m;
      const int64_t play_ns = play_start < 0 ? 0 : static_cast<int64_t>((m - play_start) * o.speed);
      rep.played_s = play_ns * 1e-9;
      std::string why;
      const auto status = source(play_ns, last_state, desired.q, loco, why);
      if (status == SourceStatus::kFinished) {
        rep.completed = true;
        ramping_down = true;
        loco = {0, 0, 0, loco.height};  // the lower body stands while the arms are handed back
        filter.stop(m);
      } else if (status == SourceStatus::kAbort) {
        abort(why);
      }
    }
    if (holding && m >= hold_until) {
      holding = false;
      ramping_down = true;
      filter.stop(m);
    }
    out = filter.apply(desired, m);
    if (o.gravity_feedforward) robot::set_gravity_feedforward(out, model, last_state.q, kinematics);
    if (o.send_loco) link.send(loco);
    if (link.send(out)) ++rep.commands_sent;
    // Tracking while playing: commanded (after the filter) against measured.
    if (s && play_start >= 0 && !holding && !ramping_down) {
      double worst = 0;
      int worst_j = 0;
      for (int i = 0; i < robot::kNumUpperBody; ++i) {
        const double e = std::abs(out.q[i] - s->q[robot::kFirstUpperBodyJoint + i]);
        sum_sq[i] += e * e;
        max_err[i] = std::max(max_err[i], e);
        if (i < robot::kNumArmTargets && e > worst) {
          worst = e;
          worst_j = i;
        }
      }
      ++samples;
      if (worst > o.max_tracking_error_rad) {
        if (error_since < 0) error_since = m;
        if ((m - error_since) * 1e-9 >= o.tracking_error_time_s)
          abort("tracking error: " + model.joints()[robot::kFirstUpperBodyJoint + worst_j].name +
                " is " + std::to_string(worst) + " rad from its target (limit " +
                std::to_string(o.max_tracking_error_rad) + ")");
      } else {
        error_since = -1;
      }
    }
    if (ramping_down && filter.phase() == robot::FilterPhase::kDone) break;
    pacer.wait();
  }
  rep.clamped = filter.clamped();
  for (int i = 0; i < robot::kNumUpperBody; ++i)
    rep.joints.push_back({model.joints()[robot::kFirstUpperBodyJoint + i].name,
                          samples ? std::sqrt(sum_sq[i] / samples) : 0.0, max_err[i]});
  return rep;
}

}  // namespace omnidp::replay
