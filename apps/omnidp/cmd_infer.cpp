#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "omnidp/inference/evaluate.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::app {

namespace {
struct InferConfig {
  std::vector<std::string> episodes;
  std::string weights;
  inference::EvaluateOptions options;
  bool json = false;
};
}  // namespace

Run add_infer(CLI::App& app) {
  auto cfg = std::make_shared<InferConfig>();
  auto* cmd = app.add_subcommand(
      "infer",
      "Run a policy (weight file) over the recorded observations of episodes and report its error "
      "against the recorded actions");
  cmd->add_option("episodes", cfg->episodes, "Episode files")->required()->check(CLI::ExistingFile);
  cmd->add_option("--weights", cfg->weights,
                  "Policy weight file (inference/python/omnidp_policy.py)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--every", cfg->options.every, "Evaluate at every N-th frame")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--max-steps", cfg->options.max_steps,
                  "At most this many evaluations per episode (0: all)")
      ->capture_default_str();
  cmd->add_option("--seed", cfg->options.seed, "Sampler noise seed")->capture_default_str();
  cmd->add_flag("--json", cfg->json, "Machine-readable report");
  return [cfg]() {
    const auto policy = inference::Policy::load(cfg->weights);
    const auto& c = policy.config();
    if (!cfg->json)
      std::fprintf(stderr,
                   "omnidp infer: policy %s: %d frames x %d points, horizon %d, %d DDIM steps, %zu "
                   "parameters\n",
                   cfg->weights.c_str(), c.frames, c.points, c.horizon, c.inference_steps,
                   policy.parameters());
    nlohmann::json out = nlohmann::json::array();
    const auto& joints = robot::RobotModel::g1().joints();
    for (const auto& e : cfg->episodes) {
      const auto r = inference::evaluate_episode(policy, e, cfg->options);
      if (cfg->json) {
        out.push_back({{"episode", e},
                       {"steps", r.steps},
                       {"steps_unmeasured", r.steps_unmeasured},
                       {"rms_rad", r.rms_rad},
                       {"first_rms_rad", r.first_rms_rad},
                       {"arms_rms_rad", r.arms_rms_rad},
                       {"hands_rms_rad", r.hands_rms_rad},
                       {"hold_rms_rad", r.hold_rms_rad},
                       {"per_joint_rms_rad", r.per_joint_rms},
                       {"step_ms_median", r.step_ms_median},
                       {"step_ms_p90", r.step_ms_p90},
                       {"loco_velocity_rms", std::isfinite(r.loco_velocity_rms)
                                                 ? nlohmann::json(r.loco_velocity_rms)
                                                 : nlohmann::json(nullptr)}});
        continue;
      }
      std::printf(
          "%s: %lld policy steps; action error RMS %.4f rad (first action %.4f; arms %.4f, hands "
          "%.4f); "
          "holding the current pose instead: %.4f rad; step %.1f ms median, %.1f ms p90\n",
          std::filesystem::path(e).filename().c_str(), static_cast<long long>(r.steps), r.rms_rad,
          r.first_rms_rad, r.arms_rms_rad, r.hands_rms_rad, r.hold_rms_rad, r.step_ms_median,
          r.step_ms_p90);
      if (r.steps_unmeasured > 0)
        std::printf(
            "  %lld steps left out: their frames lie in a joint-state silence over 100 ms (no "
            "qpos)\n",
            static_cast<long long>(r.steps_unmeasured));
      if (std::isfinite(r.loco_velocity_rms))
        std::printf("  loco vx, vy, dyaw against /loco_command: RMS %.4f (m/s, rad/s)\n",
                    r.loco_velocity_rms);
      for (int j = 0; j < 28; ++j)
        std::printf("  %-28s %.4f\n", joints[15 + j].name.c_str(), r.per_joint_rms[j]);
    }
    if (cfg->json) std::cout << out.dump(2) << "\n";
    return 0;
  };
}

}  // namespace omnidp::app
