// act-hdf5: one episode_N.hdf5 per sequence, as ACT's EpisodicDataset and get_norm_stats
// (tonyzhaozh/act utils.py) read it: /observations/qpos, /observations/qvel, /action in float32
// (ACT's own recorder writes h5py's default float32; float64 reaches its float32 model as a
// dtype error), /observations/images/<camera> uint8 [T, H, W, 3] when an image is rendered, root
// attribute sim (a numpy bool); our point cloud as /observations/point_cloud.
#include <algorithm>

#include "export_sink.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::converters::detail {

namespace {

namespace h5 = dataset::h5;

// Rows of `v` (`width` wide) as float32, `rows_out` of them: cut, or padded with the last row.
std::vector<float> fit_rows(std::span<const double> v, size_t width, size_t rows_out) {
  const size_t rows_in = width ? v.size() / width : 0;
  std::vector<float> out(rows_out * width);
  for (size_t k = 0; k < rows_out; ++k) {
    const size_t src = std::min(k, rows_in - 1);
    for (size_t c = 0; c < width; ++c) out[k * width + c] = static_cast<float>(v[src * width + c]);
  }
  return out;
}

class ActHdf5Sink final : public ExportSink {
 public:
  ActHdf5Sink(const std::filesystem::path& dir, const ExportLayout& layout, const ExportOptions& o)
      : dir_(dir), layout_(layout), pad_to_(o.pad_to) {
    std::filesystem::create_directories(dir_);
  }

  bool wants_qvel() const override { return true; }

  void write(const Sequence& s) override {
    const auto path = dir_ / ("episode_" + std::to_string(next_++) + ".hdf5");
    h5::quiet_errors();
    h5::Handle file(h5::check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                              "create " + path.string()));
    const size_t m_in = static_cast<size_t>(s.frames);
    const size_t m = pad_to_ ? static_cast<size_t>(*pad_to_) : m_in;
    const auto S = static_cast<size_t>(layout_.state_dim),
               A = static_cast<size_t>(layout_.action_dim);
    const hsize_t hm = m;
    h5::write_array(file, "/observations/qpos", H5T_NATIVE_FLOAT, fit_rows(s.state, S, m).data(),
                    {hm, S});
    h5::write_array(file, "/observations/qvel", H5T_NATIVE_FLOAT,
                    fit_rows(s.state_velocity, S, m).data(), {hm, S});
    h5::write_array(file, "/action", H5T_NATIVE_FLOAT, fit_rows(s.action, A, m).data(), {hm, A});
    write_points(file, "/observations/point_cloud", s, layout_.points, layout_.copy_point_chunks,
                 static_cast<int64_t>(m));
    if (layout_.image != CloudImageKind::kNone) {
      const size_t bytes = static_cast<size_t>(layout_.image_size) * layout_.image_size * 3;
      std::vector<uint8_t> images(m * bytes);
      for (size_t k = 0; k < m; ++k)
        std::copy_n(&s.images[std::min(k, m_in - 1) * bytes], bytes, &images[k * bytes]);
      Sequence with = s;
      with.frames = static_cast<int64_t>(m);
      with.images = images;
      write_images(file, "/observations/images/" + image_name(layout_.image), with,
                   layout_.image_size);
    }
    if (pad_to_) {
      std::vector<uint8_t> is_pad(m, 0);
      for (size_t k = m_in; k < m; ++k) is_pad[k] = 1;
      h5::write_array(file, "/observations/is_pad", H5T_NATIVE_UINT8, is_pad.data(), {hm});
      h5::write_attr(file, "num_recorded_frames", static_cast<int64_t>(std::min(m_in, m)));
      if (m > m_in) padded_ += static_cast<int64_t>(m - m_in);
      if (m < m_in) cut_ += static_cast<int64_t>(m_in - m);
    }
    h5::write_bool_attr(file, "sim", s.episode.attributes().sim);
    h5::write_attr(file, "source_episode", s.episode.path().filename().string());
    h5::write_attr(file, "source_first_frame", static_cast<int64_t>(s.first_frame));
    h5::write_attr(file, "qvel_columns",
                   std::string("the velocity of each qpos column: dq [rad/s] for joints, NaN "
                               "for loco-command columns (no velocity measured)"));
    if (!file.close()) h5::fail(path.string() + ": close");
    std::error_code ec;
    bytes_ += std::filesystem::file_size(path, ec);
  }

  uint64_t finish() override { return bytes_; }
  void report(ExportResult& r) const override {
    r.frames_padded += padded_;
    r.frames_cut += cut_;
  }

 private:
  std::filesystem::path dir_;
  ExportLayout layout_;
  std::optional<int64_t> pad_to_;
  int next_ = 0;
  uint64_t bytes_ = 0;
  int64_t padded_ = 0, cut_ = 0;
};

}  // namespace

std::unique_ptr<ExportSink> make_act_hdf5_sink(const std::filesystem::path& dir,
                                               const ExportLayout& layout,
                                               const ExportOptions& options) {
  return std::make_unique<ActHdf5Sink>(dir, layout, options);
}

}  // namespace omnidp::converters::detail
