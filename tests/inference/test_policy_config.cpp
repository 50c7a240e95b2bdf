// inference::Policy::load on weight files whose `config` is wrong: a copy of the tiny policy
// (tests/fuzz/make_policy_seed.py) with one setting changed. Each is refused at load, naming the
// setting, before the network could run on it (a GroupNorm over zero channels, a U-Net whose
// halves do not meet, a float where a count belongs); the unchanged copy loads and samples.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "omnidp/inference/policy.hpp"
#include "policy_config_file.hpp"

using namespace omnidp;

namespace {

nlohmann::json tiny_config() {
  const hid_t f = H5Fopen(OMNIDP_TINY_POLICY, H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  const hid_t a = H5Aopen(f, "config", H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  char* text = nullptr;
  EXPECT_GE(H5Aread(a, type, &text), 0);
  nlohmann::json j = nlohmann::json::parse(text);
  H5free_memory(text);
  H5Tclose(type);
  H5Aclose(a);
  H5Fclose(f);
  return j;
}

// The tiny policy's tensors with `config` as the configuration.
std::filesystem::path with_config(const nlohmann::json& config) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("omnidp_policy_config_" + std::to_string(getpid()) + ".h5");
  std::filesystem::copy_file(OMNIDP_TINY_POLICY, file,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_TRUE(test::write_policy_config(file, config.dump())) << file;
  return file;
}

std::string load_error(const nlohmann::json& config) {
  const auto file = with_config(config);
  try {
    inference::Policy::load(file);
  } catch (const std::runtime_error& e) {
    std::filesystem::remove(file);
    return e.what();
  }
  std::filesystem::remove(file);
  return "";
}

}  // namespace

TEST(PolicyConfig, TheTinyPolicyLoadsAndSamples) {
  const auto file = with_config(tiny_config());
  const auto policy = inference::Policy::load(file);
  std::filesystem::remove(file);
  const auto& c = policy.config();
  const inference::Matrix points = inference::Matrix::Zero(c.frames * c.points, 3);
  const std::vector<float> state(static_cast<size_t>(c.state_dim), 0.f);
  const inference::Matrix noise = inference::Matrix::Zero(c.horizon, c.action_dim);
  const auto action = policy.sample(points, state, noise);
  EXPECT_EQ(action.rows(), c.horizon);
  EXPECT_TRUE(action.allFinite());
}

TEST(PolicyConfig, RefusesSettingsTheNetworkCannotRunOn) {
  const nlohmann::json base = tiny_config();
  ASSERT_EQ(base.at("down_dims"), nlohmann::json::array({4}));  // the widths the cases assume
  struct Case {
    const char* setting;
    nlohmann::json value;
    const char* message;  // part of the error
  };
  const Case cases[] = {
      {"n_groups", 5, "'n_groups' 5 does not divide down_dims[0] = 4"},  // GroupNorm of 0 channels
      {"n_groups", 3, "'n_groups' 3 does not divide down_dims[0] = 4"},  // one channel left out
      {"n_groups", 0, "'n_groups' must be an integer in [1, 4096], not 0"},
      {"frames", 0, "'frames' must be an integer in [1, 64], not 0"},
      {"frames", 1e30, "'frames' must be an integer in [1, 64], not 1e+30"},
      {"points", -8, "'points' must be an integer in [1, 65536], not -8"},
      {"points", 8.5, "'points' must be an integer"},
      {"horizon", 0, "'horizon' must be an integer in [1, 1024], not 0"},
      {"train_timesteps", 0, "'train_timesteps' must be an integer in [1, 10000]"},
      {"inference_steps", 11, "'inference_steps' must be an integer in [1, 10], not 11"},
      {"inference_steps", 0, "'inference_steps' must be an integer in [1, 10], not 0"},
      {"kernel_size", 4, "'kernel_size' must be odd"},
      {"step_embed_dim", 5, "'step_embed_dim' must be even"},
      {"prediction_type", "v_prediction", "'prediction_type' must be \"epsilon\" or \"sample\""},
      {"clip_sample", 1, "'clip_sample' must be true or false"},
      {"encoder", "mean", "'encoder' must be \"tap\" or \"maxpool\""},
      {"action_layout", "upper,loco", "'action_layout' must be \"upper\" or"},
      {"action_layout", "upper,loco_velocity,loco_height",
       "'action_dim' 28 is not the 33 columns of 'action_layout'"},
      {"down_dims", nlohmann::json::array(), "'down_dims' must be a list of 1 to 16 widths"},
      {"stage_dims", nlohmann::json::array({4, -1}), "'stage_dims[1]' must be an integer"},
  };
  for (const Case& k : cases) {
    nlohmann::json bad = base;
    bad[k.setting] = k.value;
    const std::string error = load_error(bad);
    EXPECT_NE(error.find(k.message), std::string::npos)
        << k.setting << " = " << k.value.dump() << ": " << error;
    EXPECT_NE(error.find("config"), std::string::npos) << error;
  }
  nlohmann::json missing = base;
  missing.erase("horizon");
  EXPECT_NE(load_error(missing).find("'horizon' is missing"), std::string::npos);
  // A multi-level U-Net: the chunk must halve evenly at every level but the last.
  nlohmann::json levels = base;
  levels["down_dims"] = {4, 8, 8};
  levels["horizon"] = 6;
  EXPECT_NE(load_error(levels).find("'horizon' 6 must be a multiple of 2^2"), std::string::npos);
}
