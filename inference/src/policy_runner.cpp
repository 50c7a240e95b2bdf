#include "omnidp/inference/policy_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::inference {

static_assert(kUpperBodyActionColumns == g1::kNumUpperBody);

void PolicyRunnerOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("policy runner: " + what); };
  if (!(duration_s >= 0) || !std::isfinite(duration_s)) bad("duration_s must be >= 0");
  if (execute_steps < 1) bad("execute_steps must be >= 1");
  if (!(chunk_timeout_s > 0) || !std::isfinite(chunk_timeout_s)) bad("chunk_timeout_s must be > 0");
  if (!(first_chunk_s > 0) || !std::isfinite(first_chunk_s)) bad("first_chunk_s must be > 0");
  if (!(crossfade_s >= 0) || !std::isfinite(crossfade_s)) bad("crossfade_s must be >= 0");
  if (frame_period_ns <= 0) bad("frame_period_ns must be > 0");
  if (window_gap_ns <= 0) bad("window_gap_ns must be > 0");
  if (!std::isfinite(loco.vx) || !std::isfinite(loco.vy) || !std::isfinite(loco.dyaw) ||
      std::isinf(loco.height))
    bad("loco must be finite (a NaN height: leave the robot's own)");
  for (double v : loco_velocity_max)
    if (!(v >= 0) || !std::isfinite(v)) bad("loco_velocity_max must be finite and >= 0");
  replay.validate();
}

namespace {

struct Chunk {
  int64_t t_ns = 0;  // host time of the newest frame it was computed from
  Matrix actions;    // horizon × action_dim (28 targets [rad], then the loco columns if any)
};

}  // namespace

struct PolicyRunner::Impl {
  const Policy& policy;
  robot::RobotLink& link;
  PolicyRunnerOptions options;
  PolicyConfig config;

  std::mutex mutex;  // leaf: the fields below
  std::condition_variable new_frame;
  std::deque<std::pair<int64_t, std::vector<float>>> window;
  uint64_t frames_seen = 0;
  std::shared_ptr<const Chunk> chunk;
  std::string fault;      // set by the policy thread: the control loop aborts
  std::string state_gap;  // why the last frame was not stepped (an incomplete joint state)
  std::vector<double> step_ms;
  bool done = false;
  std::thread thread;

  Impl(const Policy& p, robot::RobotLink& l, const PolicyRunnerOptions& o)
      : policy(p), link(l), options(o), config(p.config()) {}

  void policy_loop();
  replay::SourceStatus target(int64_t play_ns, const robot::RobotState& s,
                              std::array<double, robot::kNumUpperBody>& q, robot::LocoCommand& loco,
                              std::string& why);

  // The control loop's own state (its thread only).
  std::optional<std::array<double, robot::kNumUpperBody>> hold_pose;
  std::shared_ptr<const Chunk> current_chunk, previous_chunk;
  int64_t switch_ns = 0;
};

// A new chunk for every new frame, from the latest window and state.
void PolicyRunner::Impl::policy_loop() {
  try {
    const PolicyConfig& c = config;
    std::normal_distribution<float> n01;
    std::mt19937_64 noise_rng(options.seed);
    uint64_t used = 0;
    Matrix points(static_cast<Eigen::Index>(c.frames) * c.points, 3),
        noise(c.horizon, c.action_dim);
    std::vector<float> state(g1::kNumJoints);
    for (;;) {
      int64_t t_frame;
      {
        std::unique_lock lock(mutex);
        new_frame.wait(lock, [&] { return done || frames_seen > used; });
        if (done) return;
        used = frames_seen;
        if (window.size() < static_cast<size_t>(c.frames)) continue;
        for (size_t f = 0; f < window.size(); ++f)
          std::copy(window[f].second.begin(), window[f].second.end(),
                    points.data() + f * c.points * 3);
        t_frame = window.back().first;
      }
      const auto s = link.state();
      if (!s) continue;
      // A joint not heard yet (the hands' state comes on its own topics) is NaN: the policy is
      // not stepped on a state it was never trained on; the first-chunk timeout names it.
      int unheard = -1;
      for (int j = 0; j < g1::kNumJoints; ++j) {
        state[j] = static_cast<float>(s->q[j]);
        if (unheard < 0 && !std::isfinite(s->q[j])) unheard = j;
      }
      if (unheard >= 0) {
        std::lock_guard lock(mutex);
        state_gap = "joint " + std::to_string(unheard) + " has no measured position yet";
        continue;
      }
      for (Eigen::Index i = 0; i < noise.size(); ++i) noise.data()[i] = n01(noise_rng);
      const int64_t t0 = monotonic_ns();
      auto next = std::make_shared<Chunk>(Chunk{t_frame, policy.sample(points, state, noise)});
      const double ms = (monotonic_ns() - t0) * 1e-6;
      std::lock_guard lock(mutex);
      if (!next->actions.allFinite()) {
        fault = "the policy produced non-finite actions";
        return;
      }
      step_ms.push_back(ms);
      chunk = std::move(next);
      state_gap.clear();
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex);
    fault = std::string("policy step failed: ") + e.what();
  }
}

replay::SourceStatus PolicyRunner::Impl::target(int64_t play_ns, const robot::RobotState& s,
                                                std::array<double, robot::kNumUpperBody>& q,
                                                robot::LocoCommand& loco, std::string& why) {
  const PolicyConfig& c = config;
  const PolicyRunnerOptions& o = options;
  if (o.duration_s > 0 && play_ns > static_cast<int64_t>(o.duration_s * 1e9))
    return replay::SourceStatus::kFinished;
  loco = o.loco;
  std::shared_ptr<const Chunk> ch;
  std::string gap;
  {
    std::lock_guard lock(mutex);
    ch = chunk;
    gap = state_gap;
    if (!fault.empty()) {
      why = fault;
      return replay::SourceStatus::kAbort;
    }
  }
  char limit[32];
  if (!ch) {  // no chunk yet: hold the pose the arms had when we took over (read once)
    if (!hold_pose) {
      hold_pose.emplace();
      for (int i = 0; i < robot::kNumUpperBody; ++i)
        (*hold_pose)[i] = s.q[robot::kFirstUpperBodyJoint + i];
    }
    q = *hold_pose;
    if (play_ns > static_cast<int64_t>(o.first_chunk_s * 1e9)) {
      std::snprintf(limit, sizeof limit, "%g", o.first_chunk_s);
      why = std::string("no action chunk within ") + limit +
            " s: " + (gap.empty() ? "are LiDAR frames arriving? (check --lidar-udp)" : gap);
      return replay::SourceStatus::kAbort;
    }
    return replay::SourceStatus::kPlay;
  }
  const int64_t now = host_time_ns();
  if (now - ch->t_ns > static_cast<int64_t>(o.chunk_timeout_s * 1e9)) {
    std::snprintf(limit, sizeof limit, "%g", o.chunk_timeout_s);
    why = std::string("no new action chunk for ") + limit + " s (" +
          (gap.empty() ? "LiDAR frames stopped or the policy is too slow: --chunk-timeout" : gap) +
          ")";
    return replay::SourceStatus::kAbort;
  }
  // Target of a chunk at `now`: its rows are frame_period_ns apart from its frame time, linear
  // between, held at the last executed row.
  const int last_row = std::min(o.execute_steps, c.horizon) - 1;
  auto target_of = [&](const Chunk& k, int i) {
    const double h = std::clamp((now - k.t_ns) / static_cast<double>(o.frame_period_ns), 0.0,
                                static_cast<double>(last_row));
    const int h0 = static_cast<int>(h), h1 = std::min(h0 + 1, c.horizon - 1);
    const double w = h - h0;
    return (1 - w) * k.actions(h0, i) + w * k.actions(h1, i);
  };
  if (ch != current_chunk) {  // a new chunk: cross-fade from the old one
    previous_chunk = current_chunk;
    current_chunk = ch;
    switch_ns = now;
  }
  const double fade = previous_chunk && o.crossfade_s > 0
                          ? std::min(1.0, (now - switch_ns) / (o.crossfade_s * 1e9))
                          : 1.0;
  auto column = [&](int i) {
    return fade >= 1.0 ? target_of(*ch, i)
                       : (1 - fade) * target_of(*previous_chunk, i) + fade * target_of(*ch, i);
  };
  for (int i = 0; i < robot::kNumUpperBody; ++i) q[i] = column(i);
  if (c.action_loco) {  // upper,loco_velocity,loco_height: vx, vy, dyaw, height, height set
    const int k = robot::kNumUpperBody;
    loco.vx = std::clamp(column(k), -o.loco_velocity_max[0], o.loco_velocity_max[0]);
    loco.vy = std::clamp(column(k + 1), -o.loco_velocity_max[1], o.loco_velocity_max[1]);
    loco.dyaw = std::clamp(column(k + 2), -o.loco_velocity_max[2], o.loco_velocity_max[2]);
    loco.height = column(k + 4) > 0.5 ? column(k + 3) : o.loco.height;
  }
  return replay::SourceStatus::kPlay;
}

PolicyRunner::PolicyRunner(const Policy& policy, robot::RobotLink& link,
                           const PolicyRunnerOptions& options)
    : impl_(std::make_unique<Impl>(policy, link, options)) {
  options.validate();
  const PolicyConfig& c = impl_->config;
  const int action_dim = action_columns(c.action_loco);
  if (c.state_dim != g1::kNumJoints || c.action_dim != action_dim)
    throw std::runtime_error("the policy's state/action sizes are " + std::to_string(c.state_dim) +
                             "/" + std::to_string(c.action_dim) + ", not the G1's " +
                             std::to_string(g1::kNumJoints) + "/" + std::to_string(action_dim) +
                             (c.action_loco ? " (upper,loco_velocity,loco_height)" : ""));
  if (c.points < 1 || c.points > 4096 || c.frames < 1 || c.horizon < 1)
    throw std::runtime_error(
        "the policy's config needs 1..4096 points, >= 1 frame and horizon >= 1");
  impl_->thread = std::thread([m = impl_.get()] { m->policy_loop(); });
}

PolicyRunner::~PolicyRunner() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->done = true;
  }
  impl_->new_frame.notify_all();
  impl_->thread.join();
}

void PolicyRunner::push_frame(int64_t t_ns, std::span<const float> xyz) {
  Impl& m = *impl_;
  const size_t keep = static_cast<size_t>(m.config.points) * 3;
  if (xyz.size() < keep)
    throw std::invalid_argument("policy runner: a frame of " + std::to_string(xyz.size() / 3) +
                                " points, the policy takes " + std::to_string(m.config.points));
  std::vector<float> pts(xyz.begin(), xyz.begin() + static_cast<long>(keep));
  {
    std::lock_guard lock(m.mutex);
    if (!m.window.empty() && t_ns - m.window.back().first > m.options.window_gap_ns)
      m.window.clear();
    m.window.emplace_back(t_ns, std::move(pts));
    while (m.window.size() > static_cast<size_t>(m.config.frames)) m.window.pop_front();
    ++m.frames_seen;
  }
  m.new_frame.notify_one();
}

PolicyRunReport PolicyRunner::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  PolicyRunReport report;
  report.replay = replay::run_targets(
      m.link,
      [&m](int64_t play_ns, const robot::RobotState& s, std::array<double, robot::kNumUpperBody>& q,
           robot::LocoCommand& loco,
           std::string& why) { return m.target(play_ns, s, q, loco, why); },
      m.options.replay, stop);
  std::lock_guard lock(m.mutex);
  report.step_ms = m.step_ms;
  report.frames = m.frames_seen;
  return report;
}

}  // namespace omnidp::inference
