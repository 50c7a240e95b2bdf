#pragma once
// The HDF5 filter callback shared by the in-process registration and the loadable plugin.
#include <hdf5.h>
#include <zstd.h>

namespace omnidp::dataset::detail {

/// Filter class for id 32015: compresses a chunk into one zstd frame, decompresses any zstd frame.
extern const H5Z_class2_t kZstdFilterClass;

/// This thread's decompression context (made on first use, freed with the thread); null when
/// out of memory.
ZSTD_DCtx* thread_dctx();

}  // namespace omnidp::dataset::detail
