#include "export_sink.hpp"

#include <algorithm>
#include <vector>

#include "omnidp/dataset/zstd_filter.hpp"

namespace omnidp::converters::detail {

namespace {
// Intermediate groups made as needed (the name may hold a path).
hid_t lcpl() {
  static const hid_t plist = [] {
    const hid_t l = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(l, 1);
    return l;
  }();
  return plist;
}
}  // namespace

void write_points(hid_t parent, const std::string& name, const Sequence& s, int points,
                  bool copy_chunks, int64_t frames_out) {
  namespace h5 = dataset::h5;
  const dataset::EpisodeReader& r = s.episode;
  const hsize_t m = static_cast<hsize_t>(frames_out >= 0 ? frames_out : s.frames),
                p = static_cast<hsize_t>(points);
  // Frame k of the output: the sequence's frame k, its last one repeated beyond (padding).
  auto source_frame = [&](hsize_t k) {
    return s.first_frame + std::min<int64_t>(static_cast<int64_t>(k), s.frames - 1);
  };
  if (copy_chunks) {
    // The episode's own pipeline (shuffle, zstd), each stored chunk written as it is.
    dataset::register_zstd_filter();
    h5::Handle dcpl(h5::check(H5Pcreate(H5P_DATASET_CREATE), name + ": dcpl"));
    const hsize_t dims[3] = {m, p, 3}, chunk[3] = {1, p, 3};
    const unsigned cd[1] = {3};
    if (H5Pset_chunk(dcpl, 3, chunk) < 0 || H5Pset_shuffle(dcpl) < 0 ||
        H5Pset_filter(dcpl, dataset::kZstdFilterId, H5Z_FLAG_MANDATORY, 1, cd) < 0)
      h5::fail(name + ": filters");
    h5::Handle space(h5::check(H5Screate_simple(3, dims, nullptr), name + ": space"));
    h5::Handle d(h5::check(
        H5Dcreate2(parent, name.c_str(), H5T_NATIVE_FLOAT, space, lcpl(), dcpl, H5P_DEFAULT),
        "create " + name));
    for (hsize_t k = 0; k < m; ++k) {
      const auto c = r.read_point_chunk(source_frame(k));
      const hsize_t offset[3] = {k, 0, 0};
      if (H5Dwrite_chunk(d, H5P_DEFAULT, c.filter_mask, offset, c.bytes.size(), c.bytes.data()) < 0)
        h5::fail(name + ": write chunk " + std::to_string(k));
    }
    return;
  }
  h5::Handle d(h5::create_fixed(parent, name, H5T_NATIVE_FLOAT, {m, p, 3}, {1, p, 3}));
  std::vector<float> xyz(static_cast<size_t>(r.attributes().points_per_frame) * 3);
  for (hsize_t k = 0; k < m; ++k) {
    read_frame_points(r, source_frame(k), xyz);
    // The first P points of the frame's row (P <= points per frame: a prefix of the sample).
    h5::write_rows(d, H5T_NATIVE_FLOAT, k, 1, xyz.data());
  }
}

void read_frame_points(const dataset::EpisodeReader& r, int64_t k, std::span<float> xyz) {
  if (r.fast_point_chunks())
    dataset::decode_point_chunk(r.read_point_chunk(k), xyz);
  else
    r.read_points(k, xyz);
}

std::string image_name(CloudImageKind kind) {
  return kind == CloudImageKind::kTop ? "lidar_top" : "lidar_ego_depth";
}

void write_images(hid_t parent, const std::string& name, const Sequence& s, int size_px) {
  namespace h5 = dataset::h5;
  const hsize_t m = static_cast<hsize_t>(s.frames), n = static_cast<hsize_t>(size_px);
  h5::Handle d(h5::create_fixed(parent, name, H5T_NATIVE_UINT8, {m, n, n, 3}, {1, n, n, 3}));
  if (m > 0) h5::write_rows(d, H5T_NATIVE_UINT8, 0, m, s.images.data());
}

}  // namespace omnidp::converters::detail
