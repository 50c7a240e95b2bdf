#include "omnidp/inference/evaluate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/frame_alignment.hpp"

namespace omnidp::inference {

EvaluateReport evaluate_episode(const Policy& policy, const std::filesystem::path& episode,
                                const EvaluateOptions& o) {
  const auto& c = policy.config();
  const dataset::EpisodeReader r(episode);
  const int64_t m = r.num_frames();
  const int ppf = r.attributes().points_per_frame;
  const std::string name = episode.filename().string();
  if (c.points > ppf)
    throw std::runtime_error(name + ": " + std::to_string(ppf) +
                             " points per frame, the policy needs " + std::to_string(c.points));
  if (m < c.frames)
    throw std::runtime_error(name + ": " + std::to_string(m) + " frames, the policy needs " +
                             std::to_string(c.frames));
  const int action_dim = action_columns(c.action_loco);
  if (c.state_dim != 43 || c.action_dim != action_dim)
    throw std::runtime_error("the policy's state/action sizes (" + std::to_string(c.state_dim) +
                             "/" + std::to_string(c.action_dim) +
                             ") are not the episode's qpos/action (43/" +
                             std::to_string(action_dim) + ")");
  const auto qpos = r.read_doubles(dataset::path::kQpos, 0, m);
  const auto action = r.read_doubles(dataset::path::kAction, 0, m);
  const auto loco =
      c.action_loco ? r.read_doubles(dataset::path::kLocoCommand, 0, m) : std::vector<double>{};
  double loco_sq = 0;
  int64_t loco_n = 0;
  std::vector<std::vector<float>> frames(static_cast<size_t>(m));  // points, loaded as needed
  std::vector<float> xyz(static_cast<size_t>(ppf) * 3);
  auto frame = [&](int64_t k) -> const std::vector<float>& {
    if (frames[k].empty()) {
      r.read_points(k, xyz);
      frames[k].assign(xyz.begin(), xyz.begin() + static_cast<long>(c.points) * 3);
    }
    return frames[k];
  };
  EvaluateReport rep;
  rep.per_joint_rms.assign(28, 0.0);
  std::vector<double> joint_sq(28, 0.0);
  std::vector<int64_t> joint_n(28, 0);
  double sq = 0, first_sq = 0, hold_sq = 0;
  int64_t n = 0, first_n = 0;
  std::vector<double> ms;
  Matrix points(static_cast<Eigen::Index>(c.frames) * c.points, 3), noise(c.horizon, c.action_dim);
  std::vector<float> state(43);
  std::normal_distribution<float> n01;
  // Frames in a joint-state silence over 100 ms have no qpos (docs/format.md): no step sees one,
  // and a chunk is compared only up to the next.
  const auto brackets = dataset::interpolation_brackets(r.stream_times(dataset::Stream::kProprio),
                                                        r.frame_times(), dataset::kMaxQposGapNs);
  auto measured = [&](int64_t k) { return brackets[k].i0 >= 0; };
  for (int64_t k = c.frames - 1; k < m; k += std::max(1, o.every)) {
    if (o.max_steps > 0 && rep.steps >= o.max_steps) break;
    bool window = true;
    for (int f = 0; f < c.frames; ++f) window &= measured(k - f);
    if (!window) {
      ++rep.steps_unmeasured;
      continue;
    }
    for (int f = 0; f < c.frames; ++f) {  // oldest first
      const auto& pts = frame(k - (c.frames - 1) + f);
      std::copy(pts.begin(), pts.end(), points.data() + static_cast<size_t>(f) * c.points * 3);
    }
    for (int j = 0; j < 43; ++j) state[j] = static_cast<float>(qpos[k * 43 + j]);
    std::mt19937_64 rng(o.seed + static_cast<uint64_t>(k));
    for (Eigen::Index i = 0; i < noise.size(); ++i) noise.data()[i] = n01(rng);
    const auto t0 = std::chrono::steady_clock::now();
    const Matrix chunk = policy.sample(points, state, noise);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    for (int h = 0; h < c.horizon && k + h < m && measured(k + h); ++h)
      for (int j = 0; j < 28; ++j) {
        const double e = chunk(h, j) - action[(k + h) * 28 + j];
        const double hold = qpos[k * 43 + 15 + j] - action[(k + h) * 28 + j];
        hold_sq += hold * hold;
        sq += e * e;
        ++n;
        joint_sq[j] += e * e;
        ++joint_n[j];
        if (h == 0) {
          first_sq += e * e;
          ++first_n;
        }
      }
    if (c.action_loco)  // vx, vy, dyaw against the recorded loco command
      for (int h = 0; h < c.horizon && k + h < m && measured(k + h); ++h)
        for (int j = 0; j < 3; ++j) {
          const double e = chunk(h, 28 + j) - loco[(k + h) * g1::kLocoDim + j];
          loco_sq += e * e;
          ++loco_n;
        }
    ++rep.steps;
  }
  double arms = 0, hands = 0;
  int64_t arms_n = 0, hands_n = 0;
  for (int j = 0; j < 28; ++j) {
    rep.per_joint_rms[j] = joint_n[j] ? std::sqrt(joint_sq[j] / joint_n[j]) : 0;
    (j < g1::kNumArmTargets ? arms : hands) += joint_sq[j];
    (j < g1::kNumArmTargets ? arms_n : hands_n) += joint_n[j];
  }
  rep.rms_rad = n ? std::sqrt(sq / n) : 0;
  rep.hold_rms_rad = n ? std::sqrt(hold_sq / n) : 0;
  rep.first_rms_rad = first_n ? std::sqrt(first_sq / first_n) : 0;
  rep.arms_rms_rad = arms_n ? std::sqrt(arms / arms_n) : 0;
  rep.hands_rms_rad = hands_n ? std::sqrt(hands / hands_n) : 0;
  if (loco_n) rep.loco_velocity_rms = std::sqrt(loco_sq / loco_n);
  std::sort(ms.begin(), ms.end());
  if (!ms.empty()) {
    rep.step_ms_median = ms[ms.size() / 2];
    rep.step_ms_p90 = ms[ms.size() * 9 / 10];
  }
  return rep;
}

}  // namespace omnidp::inference
