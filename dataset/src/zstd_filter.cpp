#include "omnidp/dataset/zstd_filter.hpp"

#include <mutex>
#include <stdexcept>

#include "zstd_codec.hpp"

namespace omnidp::dataset {

void register_zstd_filter() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] {
    // Registered outright, never asked for first: H5Zfilter_avail() searches HDF5_PLUGIN_PATH
    // and would dlopen the plugin build of this codec into the process, which then decodes with
    // that copy instead of this one (and, with LLVM 14 on glibc 2.36, its thread-locals in a
    // dlopen'ed module crash LeakSanitizer's scan at exit).
    ok = H5Zregister(&detail::kZstdFilterClass) >= 0;
  });
  if (!ok) throw std::runtime_error("HDF5: could not register the Zstandard filter 32015");
}

}  // namespace omnidp::dataset
