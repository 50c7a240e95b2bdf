#include "export_sink.hpp"

#include <vector>

namespace omnidp::converters::detail {

void write_points(hid_t parent, const std::string& name, const Sequence& s, int points) {
  namespace h5 = dataset::h5;
  const dataset::EpisodeReader& r = s.episode;
  const hsize_t m = static_cast<hsize_t>(s.frames), p = static_cast<hsize_t>(points);
  h5::Handle d(h5::create_fixed(parent, name, H5T_NATIVE_FLOAT, {m, p, 3}, {1, p, 3}));
  std::vector<float> xyz(static_cast<size_t>(r.attributes().points_per_frame) * 3);
  for (hsize_t k = 0; k < m; ++k) {
    const int64_t frame = s.first_frame + static_cast<int64_t>(k);
    if (r.fast_point_chunks())
      dataset::decode_point_chunk(r.read_point_chunk(frame), xyz);
    else
      r.read_points(frame, xyz);
    // The first P points of the frame's row (P <= points per frame: a prefix of the sample).
    std::vector<float> row(xyz.begin(), xyz.begin() + static_cast<long>(p * 3));
    h5::write_rows(d, H5T_NATIVE_FLOAT, k, 1, row.data());
  }
}

}  // namespace omnidp::converters::detail
