// act-hdf5: one episode_N.hdf5 per sequence, as ACT's EpisodicDataset (utils.py) reads it:
// /observations/qpos, /observations/qvel (when the state is qpos), /action, root attribute sim
// (a numpy bool), and the point cloud as /observations/point_cloud.
#include "export_sink.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::converters::detail {

namespace {

namespace h5 = dataset::h5;

class ActHdf5Sink final : public ExportSink {
 public:
  ActHdf5Sink(const std::filesystem::path& dir, const ExportLayout& layout)
      : dir_(dir), layout_(layout) {
    std::filesystem::create_directories(dir_);
  }

  bool wants_qvel() const override { return layout_.state == StateSelection{StatePart::kQpos}; }

  void write(const Sequence& s) override {
    const auto path = dir_ / ("episode_" + std::to_string(next_++) + ".hdf5");
    h5::quiet_errors();
    h5::Handle file(h5::check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                              "create " + path.string()));
    const hsize_t m = static_cast<hsize_t>(s.frames), joints = g1::kNumJoints;
    h5::write_array(file, "/observations/qpos", H5T_NATIVE_DOUBLE, s.state.data(),
                    {m, static_cast<hsize_t>(layout_.state_dim)});
    if (wants_qvel())
      h5::write_array(file, "/observations/qvel", H5T_NATIVE_DOUBLE, s.qvel.data(), {m, joints});
    write_points(file, "/observations/point_cloud", s, layout_.points);
    h5::write_array(file, "/action", H5T_NATIVE_DOUBLE, s.action.data(),
                    {m, static_cast<hsize_t>(layout_.action_dim)});
    h5::write_bool_attr(file, "sim", s.episode.attributes().sim);
    h5::write_attr(file, "source_episode", s.episode.path().filename().string());
    h5::write_attr(file, "source_first_frame", static_cast<int64_t>(s.first_frame));
    if (!file.close()) h5::fail(path.string() + ": close");
    std::error_code ec;
    bytes_ += std::filesystem::file_size(path, ec);
  }

  uint64_t finish() override { return bytes_; }

 private:
  std::filesystem::path dir_;
  ExportLayout layout_;
  int next_ = 0;
  uint64_t bytes_ = 0;
};

}  // namespace

std::unique_ptr<ExportSink> make_act_hdf5_sink(const std::filesystem::path& dir,
                                               const ExportLayout& layout) {
  return std::make_unique<ActHdf5Sink>(dir, layout);
}

}  // namespace omnidp::converters::detail
