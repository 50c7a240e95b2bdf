// The policy weight file's `config` (inference/policy.hpp): the input is the JSON config, written
// into a copy of a real (tiny) weight file (tests/fuzz/data/policy_tiny.h5, make_policy_seed.py)
// whose tensors stay. What loads must run: sizes that do not match the tensors, negative or
// huge dimensions, wrong types are refused naming the setting. (The file's HDF5 metadata is
// libhdf5's to parse: see fuzz_episode_reader.)
#include <hdf5.h>

#include <cmath>

#include "fuzz_support.hpp"
#include "omnidp/inference/policy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  static const auto dir = fuzz::scratch_dir("policy");
  const auto file = dir / "policy.h5";
  std::filesystem::copy_file(OMNIDP_POLICY_SEED, file,
                             std::filesystem::copy_options::overwrite_existing);
  {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    FUZZ_CHECK(f >= 0, "cannot open the seed weight file");
    H5Adelete(f, "config");
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(f, "config", type, space, H5P_DEFAULT, H5P_DEFAULT);
    const std::string text(
        fuzz::as_text(data, size).substr(0, fuzz::as_text(data, size).find('\0')));
    const char* p = text.c_str();
    H5Awrite(a, type, &p);
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
    H5Fclose(f);
  }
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
