#include "omnidp/dataset/zstd_filter.hpp"

#include <mutex>
#include <stdexcept>

#include "zstd_codec.hpp"

namespace omnidp::dataset {

void register_zstd_filter() {
  static std::once_flag once;
  static bool ok = false;
  std::call_once(once, [] {
    ok = H5Zfilter_avail(kZstdFilterId) > 0 || H5Zregister(&detail::kZstdFilterClass) >= 0;
  });
  if (!ok) throw std::runtime_error("HDF5: could not register the Zstandard filter 32015");
}

}  // namespace omnidp::dataset
