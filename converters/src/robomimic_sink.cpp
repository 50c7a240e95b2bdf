// robomimic: one HDF5 file as robomimic's SequenceDataset (robomimic/utils/dataset.py) and
// get_dataset_info.py read it — data/demo_N with obs/*, next_obs/* (the default config loads
// them: train.hdf5_load_next_obs), actions, rewards, dones and num_samples; data's total and
// env_args (a JSON string); mask/train and mask/valid as byte strings (np.array(..., dtype="S"),
// as its split_train_val.py writes them).
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "export_sink.hpp"
#include "omnidp/g1_layout.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::converters::detail {

namespace {

namespace h5 = dataset::h5;

// The range each action column is scaled from: URDF joint limits for joint targets; for the
// loco command the teleop's caps (teleop/loco_mapping.hpp defaults: |vx| <= 0.5 m/s, |vy| <=
// 0.3 m/s, |dyaw| <= 0.6 rad/s, height 0.30..0.74 m; loco_height's 0..0.74 m, its 0 standing
// for none commanded, and its flag 0..1).
std::vector<std::pair<double, double>> action_ranges(const ActionSelection& parts) {
  const auto& joints = robot::RobotModel::g1().joints();
  const std::pair<double, double> loco[g1::kLocoDim] = {
      {-0.5, 0.5}, {-0.3, 0.3}, {-0.6, 0.6}, {0.30, 0.74}};
  std::vector<std::pair<double, double>> out;
  for (const auto part : parts) {
    const Columns c = columns(part);
    for (int i = 0; i < c.count; ++i) {
      if (c.source == Source::kLoco) {
        out.push_back(loco[c.first + i]);
      } else if (c.source == Source::kLocoHeight) {  // 0: none commanded; the flag 0 or 1
        out.emplace_back(0.0, i == 0 ? loco[3].second : 1.0);
      } else {
        const auto& j = joints.at(static_cast<size_t>(g1::kFirstUpperBodyJoint + c.first + i));
        out.emplace_back(j.lower, j.upper);
      }
    }
  }
  return out;
}

// A 1-D dataset of fixed-length byte strings (numpy "S"), as h5py stores np.array(..., "S").
void write_byte_strings(hid_t loc, const std::string& name, const std::vector<std::string>& v) {
  size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size());
  std::vector<char> buf(v.size() * len, '\0');
  for (size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), &buf[i * len]);
  h5::Handle type(H5Tcopy(H5T_C_S1));
  if (H5Tset_size(type, len) < 0 || H5Tset_strpad(type, H5T_STR_NULLPAD) < 0)
    h5::fail(name + ": string type");
  h5::Handle d(h5::create_fixed(loc, name, type, {v.size()}));
  if (!v.empty() && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    h5::fail(name + ": write");
}

// next_obs/name: obs/name moved one step earlier, the last step repeated (dones = 1 there, so
// no algorithm bootstraps from it). A virtual dataset over obs/name: no bytes are copied.
void write_next_points(hid_t demo, const std::string& demo_path, const Sequence& s, int points) {
  const hsize_t m = static_cast<hsize_t>(s.frames), p = static_cast<hsize_t>(points);
  const hsize_t dims[3] = {m, p, 3};
  h5::Handle dst_space(h5::check(H5Screate_simple(3, dims, nullptr), "next_obs space"));
  h5::Handle src_space(h5::check(H5Screate_simple(3, dims, nullptr), "obs space"));
  h5::Handle dcpl(h5::check(H5Pcreate(H5P_DATASET_CREATE), "next_obs dcpl"));
  const std::string src = demo_path + "/obs/point_cloud";
  auto map = [&](hsize_t dst0, hsize_t src0, hsize_t count) {
    const hsize_t d0[3] = {dst0, 0, 0}, s0[3] = {src0, 0, 0}, n[3] = {count, p, 3};
    if (H5Sselect_hyperslab(dst_space, H5S_SELECT_SET, d0, nullptr, n, nullptr) < 0 ||
        H5Sselect_hyperslab(src_space, H5S_SELECT_SET, s0, nullptr, n, nullptr) < 0 ||
        H5Pset_virtual(dcpl, dst_space, ".", src.c_str(), src_space) < 0)
      h5::fail(demo_path + "/next_obs/point_cloud: virtual mapping");
  };
  if (m > 1) map(0, 1, m - 1);
  if (m > 0) map(m - 1, m - 1, 1);
  H5Sselect_all(dst_space);
  h5::Handle g(h5::create_groups(demo, "next_obs"));
  h5::Handle d(h5::check(
      H5Dcreate2(g, "point_cloud", H5T_NATIVE_FLOAT, dst_space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
      demo_path + "/next_obs/point_cloud: create"));
}

// Rows of `v` (`width` wide) one step on, the last repeated.
template <typename T>
std::vector<T> next_rows(std::span<const T> v, size_t width) {
  std::vector<T> out(v.begin(), v.end());
  if (v.size() > width) {
    std::copy(v.begin() + static_cast<long>(width), v.end(), out.begin());
    std::copy(v.end() - static_cast<long>(width), v.end(), out.end() - static_cast<long>(width));
  }
  return out;
}

class RobomimicSink final : public ExportSink {
 public:
  RobomimicSink(const std::filesystem::path& path, const ExportLayout& layout,
                const ExportOptions& o)
      : path_(path),
        layout_(layout),
        normalize_(o.normalize_actions),
        val_fraction_(o.val_fraction),
        ranges_(action_ranges(layout.action)) {
    h5::quiet_errors();
    file_ = h5::Handle(h5::check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                                 "create " + path_.string()));
    data_ = h5::Handle(h5::create_groups(file_, "data"));
  }

  bool wants_qvel() const override { return true; }

  void write(const Sequence& s) override {
    const std::string name = "demo_" + std::to_string(next_++);
    h5::Handle g(h5::create_groups(data_, name));
    const hsize_t m = static_cast<hsize_t>(s.frames), joints = g1::kNumJoints;
    const hsize_t S = static_cast<hsize_t>(layout_.state_dim);
    for (const bool next : {false, true}) {
      const std::string o = next ? "next_obs/" : "obs/";
      auto shifted = [&](std::span<const double> v, size_t w) {
        return next ? next_rows(v, w) : std::vector<double>(v.begin(), v.end());
      };
      h5::write_array(g, o + "state", H5T_NATIVE_DOUBLE, shifted(s.state, S).data(), {m, S});
      h5::write_array(g, o + "qpos", H5T_NATIVE_DOUBLE, shifted(s.qpos, joints).data(),
                      {m, joints});
      h5::write_array(g, o + "qvel", H5T_NATIVE_DOUBLE, shifted(s.qvel, joints).data(),
                      {m, joints});
      if (layout_.image != CloudImageKind::kNone) {
        const size_t bytes = static_cast<size_t>(layout_.image_size) * layout_.image_size * 3;
        Sequence im = s;
        const auto moved = next ? next_rows(s.images, bytes) : std::vector<uint8_t>{};
        if (next) im.images = moved;
        write_images(g, o + image_name(layout_.image), im, layout_.image_size);
      }
      if (!next)
        write_points(g, "obs/point_cloud", s, layout_.points, layout_.copy_point_chunks);
      else
        write_next_points(g, "/data/" + name, s, layout_.points);
    }
    std::vector<double> actions(s.action.begin(), s.action.end());
    if (normalize_) {
      const size_t A = ranges_.size();
      for (size_t i = 0; i < actions.size(); ++i) {
        const auto [lo, hi] = ranges_[i % A];
        double v = (actions[i] - (lo + hi) / 2) / ((hi - lo) / 2);
        if (v < -1 || v > 1) {
          ++clipped_;
          v = std::clamp(v, -1.0, 1.0);
        }
        actions[i] = v;
      }
    }
    h5::write_array(g, "actions", H5T_NATIVE_DOUBLE, actions.data(),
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
    const nlohmann::json env = {
        {"env_name", "omnidp_unitree_g1_mid360"},
        {"type", 2},
        {"env_kwargs",
         {{"robot", "unitree_g1_29dof_dex3"},
          {"lidar", "livox_mid360"},
          {"state", to_text(layout_.state)},
          {"action", to_text(layout_.action)},
          {"actions_normalized", normalize_},
          {"points", layout_.points},
          // null when no episode had two frames
          {"frame_hz", std::isfinite(layout_.frame_hz)
                           ? nlohmann::json(std::round(layout_.frame_hz * 100) / 100)
                           : nlohmann::json(nullptr)}}}};
    h5::write_attr(data_, "env_args", env.dump());
    if (normalize_) {
      std::vector<double> scale, offset;
      for (const auto& [lo, hi] : ranges_) {
        scale.push_back((hi - lo) / 2);
        offset.push_back((lo + hi) / 2);
      }
      h5::write_attr(data_, "action_scale", scale);
      h5::write_attr(data_, "action_offset", offset);
    }
    // robomimic's split: int(fraction × N) demos for validation, here evenly spread.
    const int n = next_, n_valid = static_cast<int>(val_fraction_ * n);
    std::vector<bool> is_valid(static_cast<size_t>(n), false);
    for (int j = 0; j < n_valid; ++j)
      is_valid[static_cast<size_t>((2 * static_cast<int64_t>(j) + 1) * n / (2 * n_valid))] = true;
    std::vector<std::string> train, valid;
    for (int i = 0; i < n; ++i)
      (is_valid[static_cast<size_t>(i)] ? valid : train).push_back("demo_" + std::to_string(i));
    {
      h5::Handle mask(h5::create_groups(file_, "mask"));
      write_byte_strings(mask, "train", train);
      if (!valid.empty()) write_byte_strings(mask, "valid", valid);
    }
    data_.reset();
    if (!file_.close()) h5::fail(path_.string() + ": close");
    std::error_code ec;
    return std::filesystem::file_size(path_, ec);
  }
  void report(ExportResult& r) const override { r.action_values_clipped += clipped_; }

 private:
  std::filesystem::path path_;
  ExportLayout layout_;
  bool normalize_;
  double val_fraction_;
  std::vector<std::pair<double, double>> ranges_;
  h5::Handle file_, data_;
  int next_ = 0;
  int64_t total_ = 0, clipped_ = 0;
};

}  // namespace

std::unique_ptr<ExportSink> make_robomimic_sink(const std::filesystem::path& file,
                                                const ExportLayout& layout,
                                                const ExportOptions& options) {
  return std::make_unique<RobomimicSink>(file, layout, options);
}

}  // namespace omnidp::converters::detail
