// The policy weight file's `config` (inference/policy.hpp): the input is the JSON config, written
// into a copy of a real (tiny) weight file (tests/fuzz/data/policy_tiny.h5, make_policy_seed.py)
// whose tensors stay. What loads must run: sizes that do not match the tensors, negative or
// huge dimensions, wrong types are refused naming the setting. (The file's HDF5 metadata is
// libhdf5's to parse: see fuzz_episode_reader.)
#include <hdf5.h>

#include <cmath>

#include "fuzz_support.hpp"
#include "omnidp/inference/policy.hpp"
#include "policy_config_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  static const auto dir = fuzz::scratch_dir("policy");
  const auto file = dir / "policy.h5";
  std::filesystem::copy_file(OMNIDP_POLICY_SEED, file,
                             std::filesystem::copy_options::overwrite_existing);
  const std::string text(fuzz::as_text(data, size).substr(0, fuzz::as_text(data, size).find('\0')));
  FUZZ_CHECK(test::write_policy_config(file, text), "cannot rewrite the seed weight file");
  try {
    const auto policy = inference::Policy::load(file);
    const auto& c = policy.config();
    inference::Matrix points = inference::Matrix::Zero(c.frames * c.points, 3);
    std::vector<float> state(static_cast<size_t>(c.state_dim), 0.0f);
    inference::Matrix noise = inference::Matrix::Zero(c.horizon, c.action_dim);
    const auto action = policy.sample(points, state, noise);
    FUZZ_CHECK(action.rows() == c.horizon && action.cols() == c.action_dim,
               "action of the wrong shape");
    FUZZ_CHECK(action.allFinite(), "a loaded policy gave non-finite actions");
  } catch (const std::runtime_error&) {  // names the file and the tensor or setting
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
