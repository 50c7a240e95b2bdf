#pragma once
// The omnidp policy forward pass on Eigen (no ML framework at run time): point encoder with
// Time-Aware Attention Pooling over the last T frames (or max pooling, the ablation baseline), a
// FiLM-conditioned 1-D conv U-Net and a DDIM sampler producing a chunk of 28-D joint targets. Same
// network as inference/python/omnidp_policy.py (weights: docs/inference.md).

#include <Eigen/Dense>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace omnidp::inference {

/// The network's shape, read from the weight file's `config` attribute (JSON keys of the same
/// names; `prediction_type` "epsilon" | "sample" gives predict_epsilon). The defaults are those of
/// inference/python/omnidp_policy.py's DEFAULT_CONFIG. Layout in docs/inference.md.
struct PolicyConfig {
  // Observation: T frames of P points (metres, the LiDAR's frame), oldest first; frame k's age
  // is τ = (T−1−k)/(T−1), newest 0.
  int frames = 3;     ///< T
  int points = 1024;  ///< P: the first P points of a recorded (uniformly sampled) frame
  // Point encoder: per point Linear → LayerNorm → ReLU, one stage per width; every stage after
  // the first also sees the max over all T·P points of the previous stage.
  std::vector<int> stage_dims{64, 128};  ///< stage widths
  int feature_dim = 128;                 ///< per-point feature and global feature width
  int attention_hidden = 64;             ///< hidden width of the attention logit MLP
  bool attention_uses_feature = true;    ///< logit from [feature, τ]; false: from τ alone
  /// `"encoder": "maxpool"` (the ablation baseline, trained with T = 1): the global feature is
  /// the max over all T·P projected point features; no attention tensors. Default "tap".
  bool max_pooling = false;
  // Decoder: a 1-D temporal conv U-Net over a chunk [horizon × action_dim], FiLM-conditioned on
  // [step embedding, global feature, state].
  int state_dim = 43;   ///< joint state, radians, in /observations/qpos order
  int action_dim = 28;  ///< joint targets, radians, in /action order (arms 14, hands 14)
  /// `"action_layout"` (train.py --action, the export's --action text): "upper" (absent in
  /// older files), action_dim 28; "upper,loco_velocity,loco_height": action_dim 33, the 28
  /// targets then vx, vy [m/s], dyaw [rad/s], height [m], height commanded (1) or not (0).
  bool action_loco = false;
  int horizon = 16;                     ///< chunk rows, one per frame (10 Hz: 1.6 s)
  int step_embed_dim = 64;              ///< sinusoidal diffusion-step embedding width
  std::vector<int> down_dims{64, 128};  ///< U-Net level widths (stride-2 down, transposed up)
  int kernel_size = 5;                  ///< Conv1d kernel along time
  int n_groups = 8;                     ///< GroupNorm groups
  // Sampler: DDIM (η = 0) over a squared-cosine schedule.
  int train_timesteps = 100;    ///< diffusion steps of the schedule
  int inference_steps = 10;     ///< DDIM steps per chunk (t = 90, 80, … 0 for 100 / 10)
  bool predict_epsilon = true;  ///< the network predicts the noise; false: the clean sample
  bool clip_sample = true;      ///< x₀ clipped to [−1, 1] (actions scaled by action_min/max)
};

/// Action columns of a layout: the 28 upper-body targets, then for "upper,loco_velocity,
/// loco_height" (PolicyConfig::action_loco) the 5 loco columns.
inline constexpr int kUpperBodyActionColumns = 28;
inline constexpr int kLocoActionColumns = 5;
constexpr int action_columns(bool action_loco) {
  return kUpperBodyActionColumns + (action_loco ? kLocoActionColumns : 0);
}

/// Row-major float matrix: one row per point / time step.
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class Policy {
 public:
  /// Loads a weight file. Throws std::runtime_error naming the file and the missing tensor.
  static Policy load(const std::filesystem::path& weights);
  ~Policy();
  Policy(Policy&&) noexcept;
  Policy& operator=(Policy&&) noexcept;

  const PolicyConfig& config() const;
  /// Global conditioning: encoder feature of `points` ([frames × points] × 3, oldest frame first)
  /// followed by the state (43).
  Eigen::VectorXf global_cond(const Matrix& points, std::span<const float> state) const;
  /// One U-Net evaluation: x [horizon × action_dim] at diffusion step t.
  Matrix denoise(const Matrix& x, int t, const Eigen::VectorXf& global_cond) const;
  /// The full sampler from `noise` [horizon × action_dim]; actions in radians.
  Matrix sample(const Matrix& points, std::span<const float> state, const Matrix& noise) const;
  /// Parameters and their bytes (for reports).
  size_t parameters() const;

 private:
  Policy();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::inference
