// Loadable HDF5 plugin: lets any HDF5 program decode our files with HDF5_PLUGIN_PATH set.
#include <H5PLextern.h>

#include "zstd_codec.hpp"

extern "C" {
H5PL_type_t H5PLget_plugin_type(void) { return H5PL_TYPE_FILTER; }
const void* H5PLget_plugin_info(void) { return &omnidp::dataset::detail::kZstdFilterClass; }
}
