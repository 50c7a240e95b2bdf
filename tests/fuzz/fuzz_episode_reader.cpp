// Episode files (dataset/episode_reader.hpp) as `omnidp info` and `omnidp validate` read them:
// open (the format contract is checked), read every stream and frame, run the validator.
//
// Mutations go into the files' data — the bytes of every chunk and contiguous dataset, which our
// code decodes (the Zstandard filter, the direct point-chunk decoder) and judges (the reader's
// checks, the validator) — never into HDF5's own metadata (object headers, B-trees, heaps):
// parsing those is libhdf5's, whose 1.10.8 hangs in H5HG_read on a corrupt global heap, overlaps
// a memcpy there and crashes on a corrupt heap reference of a variable-length string (all found
// by this target before its mutations were confined; not ours to fix).
#include <hdf5.h>

#include <algorithm>
#include <random>
#include <vector>

#include "fuzz_support.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/validation/validate.hpp"

namespace {

struct Region {
  uint64_t offset = 0, size = 0;
};

herr_t collect(hid_t root, const char* name, const H5O_info_t* info, void* out) {
  if (info->type != H5O_TYPE_DATASET) return 0;
  auto& regions = *static_cast<std::vector<Region>*>(out);
  const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
  if (d < 0) return 0;
  // Variable-length strings hold global-heap references, not data: HDF5's metadata too.
  const hid_t type = H5Dget_type(d);
  const bool heap_refs = H5Tget_class(type) == H5T_VLEN || H5Tis_variable_str(type) > 0;
  H5Tclose(type);
  if (heap_refs) {
    H5Dclose(d);
    return 0;
  }
  const hid_t plist = H5Dget_create_plist(d);
  const H5D_layout_t layout = H5Pget_layout(plist);
  if (layout == H5D_CHUNKED) {
    const hid_t space = H5Dget_space(d);
    hsize_t n = 0;
    H5Dget_num_chunks(d, space, &n);
    for (hsize_t i = 0; i < n; ++i) {
      hsize_t offset[8];
      unsigned mask = 0;
      haddr_t addr = 0;
      hsize_t size = 0;
      if (H5Dget_chunk_info(d, space, i, offset, &mask, &addr, &size) >= 0 && size > 0)
        regions.push_back({addr, size});
    }
    H5Sclose(space);
  } else if (layout == H5D_CONTIGUOUS) {
    const haddr_t addr = H5Dget_offset(d);
    const hsize_t size = H5Dget_storage_size(d);
    if (addr != HADDR_UNDEF && size > 0) regions.push_back({addr, size});
  }
  H5Pclose(plist);
  H5Dclose(d);
  return 0;
}

// The data regions of the file held in `data` (empty when HDF5 cannot open it).
std::vector<Region> data_regions(const uint8_t* data, size_t size) {
  static const auto dir = omnidp::fuzz::scratch_dir("episode-mutator");
  const auto file = dir / "input.h5";
  omnidp::fuzz::write_bytes(file, data, size);
  std::vector<Region> regions;
  H5E_auto2_t fn = nullptr;
  void* fn_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &fn, &fn_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f >= 0) {
    H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &regions, H5O_INFO_BASIC);
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, fn, fn_data);
  std::vector<Region> inside;
  for (const auto& r : regions)
    if (r.offset < size && r.size <= size - r.offset) inside.push_back(r);
  return inside;
}

}  // namespace

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  const auto regions = data_regions(data, size);
  if (regions.empty()) return size;  // not an HDF5 file we can map: left as it is
  std::mt19937 rng(seed);
  const Region r = regions[std::uniform_int_distribution<size_t>(0, regions.size() - 1)(rng)];
  // Size-preserving within the region: HDF5's index of the chunk stays true.
  std::vector<uint8_t> bytes(data + r.offset, data + r.offset + r.size);
  const size_t n = LLVMFuzzerMutate(bytes.data(), bytes.size(), bytes.size());
  std::copy_n(bytes.begin(), std::min(n, bytes.size()), data + r.offset);
  (void)max_size;
  return size;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  static const auto dir = fuzz::scratch_dir("episode");
  const auto file = dir / "episode_000000.h5";
  fuzz::write_bytes(file, data, size);
  try {
    dataset::EpisodeReader r(file);
    for (int64_t k = 0; k < r.num_frames(); ++k) {
      const auto f = r.frame(k);
      (void)f;
    }
    using dataset::Stream;
    (void)r.read_proprio(0, r.num_rows(Stream::kProprio));
    (void)r.read_commands(0, r.num_rows(Stream::kCommand));
    (void)r.read_teleop(0, r.num_rows(Stream::kTeleop));
    for (const auto& s : r.storage()) (void)s;
  } catch (const dataset::EpisodeError&) {
  }
  const auto report = validation::validate_episode(file);  // never throws: findings instead
  FUZZ_CHECK(report.readable || report.errors() > 0, "an unreadable episode passed validation");
  return 0;
}
