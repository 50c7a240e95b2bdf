// robomimic: one HDF5 file as robomimic's SequenceDataset reads it — data/demo_N with obs/*,
// actions, rewards, dones and num_samples; data's total and env_args (a JSON string).
#include <nlohmann/json.hpp>

#include "export_sink.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::converters::detail {

namespace {

namespace h5 = dataset::h5;

class RobomimicSink final : public ExportSink {
 public:
  RobomimicSink(const std::filesystem::path& path, const ExportLayout& layout)
      : path_(path), layout_(layout) {
    h5::quiet_errors();
    file_ = h5::Handle(h5::check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                 "create " + path_.string()));
    data_ = h5::Handle(h5::create_groups(file_, "data"));
  }

  bool wants_qvel() const override { return true; }

  void write(const Sequence& s) override {
    h5::Handle g(h5::create_groups(data_, "demo_" + std::to_string(next_++)));
    const hsize_t m = static_cast<hsize_t>(s.frames), joints = g1::kNumJoints;
    h5::write_array(g, "obs/state", H5T_NATIVE_DOUBLE, s.state.data(),
                    {m, static_cast<hsize_t>(layout_.state_dim)});
    h5::write_array(g, "obs/qpos", H5T_NATIVE_DOUBLE, s.qpos.data(), {m, joints});
    h5::write_array(g, "obs/qvel", H5T_NATIVE_DOUBLE, s.qvel.data(), {m, joints});
    write_points(g, "obs/point_cloud", s, layout_.points);
    h5::write_array(g, "actions", H5T_NATIVE_DOUBLE, s.action.data(),
                    {m, static_cast<hsize_t>(layout_.action_dim)});
    std::vector<double> rewards(m, 0.0);
    std::vector<int64_t> dones(m, 0);
    if (m > 0) {
      dones.back() = 1;
      // Only the sequence that ends the episode ends in its success.
      rewards.back() = s.ends_episode && s.episode.attributes().success == 1 ? 1.0 : 0.0;
    }
    h5::write_array(g, "rewards", H5T_NATIVE_DOUBLE, rewards.data(), {m});
    h5::write_array(g, "dones", H5T_NATIVE_INT64, dones.data(), {m});
    h5::write_attr(g, "num_samples", static_cast<int64_t>(m));
    h5::write_attr(g, "source_episode", s.episode.path().filename().string());
    h5::write_attr(g, "source_first_frame", static_cast<int64_t>(s.first_frame));
    total_ += s.frames;
  }

  uint64_t finish() override {
    h5::write_attr(data_, "total", total_);
    const nlohmann::json env = {{"env_name", "omnidp_unitree_g1_mid360"},
                                {"type", 2},
                                {"env_kwargs",
                                 {{"robot", "unitree_g1_29dof_dex3"},
                                  {"lidar", "livox_mid360"},
                                  {"state", to_text(layout_.state)},
                                  {"action", to_text(layout_.action)},
                                  {"points", layout_.points},
                                  {"frame_hz", 10}}}};
    h5::write_attr(data_, "env_args", env.dump());
    data_.reset();
    if (!file_.close()) h5::fail(path_.string() + ": close");
    std::error_code ec;
    return std::filesystem::file_size(path_, ec);
  }

 private:
  std::filesystem::path path_;
  ExportLayout layout_;
  h5::Handle file_, data_;
  int next_ = 0;
  int64_t total_ = 0;
};

}  // namespace

std::unique_ptr<ExportSink> make_robomimic_sink(const std::filesystem::path& file,
                                                const ExportLayout& layout) {
  return std::make_unique<RobomimicSink>(file, layout);
}

}  // namespace omnidp::converters::detail
