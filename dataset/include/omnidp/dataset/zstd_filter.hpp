#pragma once

namespace omnidp::dataset {

/// HDF5 filter id registered for Zstandard with The HDF Group (same id as hdf5plugin's zstd).
inline constexpr int kZstdFilterId = 32015;

/// Registers the Zstandard filter (id 32015, cd_values[0] = level) with the HDF5 library of this
/// process. Idempotent and thread-safe; the episode reader and writer call it themselves.
void register_zstd_filter();

}  // namespace omnidp::dataset
