#pragma once
// Rewrites the `config` attribute of a policy weight file (inference/policy.hpp) in place: the
// unit tests and the fuzzer of the config's checks, on a copy of a real (tiny) weight file whose
// tensors stay.

#include <hdf5.h>

#include <filesystem>
#include <string>

namespace omnidp::test {

/// Replaces `file`'s root attribute "config" with `config_text` (a variable-length UTF-8
/// string). Returns false when the file cannot be opened or the attribute not written.
inline bool write_policy_config(const std::filesystem::path& file, const std::string& config_text) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) return false;
  if (H5Aexists(f, "config") > 0) H5Adelete(f, "config");
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, "config", type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = config_text.c_str();
  const bool written = a >= 0 && H5Awrite(a, type, &p) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  return H5Fclose(f) >= 0 && written;
}

}  // namespace omnidp::test
