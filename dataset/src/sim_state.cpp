#include "omnidp/dataset/sim_state.hpp"

#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/dataset/zstd_filter.hpp"

namespace omnidp::dataset {

namespace {
constexpr int kPoseDim = 7;
}

void write_sim_state(const std::filesystem::path& episode, const SimState& s) {
  const std::string name = episode.filename().string();
  const size_t objects = s.object_names.size(), rows = s.t_ns.size();
  if (s.object_pose.size() != rows * objects * kPoseDim)
    throw EpisodeError(name + ": /raw/sim: object_pose has " +
                       std::to_string(s.object_pose.size()) + " values, expected " +
                       std::to_string(rows) + " x " + std::to_string(objects) + " x 7");
  if (!s.base_pose.empty() && s.base_pose.size() != rows * 4)
    throw EpisodeError(name + ": /raw/sim: base_pose has " + std::to_string(s.base_pose.size()) +
                       " values, expected " + std::to_string(rows) + " x 4 (or none)");
  for (size_t i = 1; i < rows; ++i)
    if (s.t_ns[i] <= s.t_ns[i - 1])
      throw EpisodeError(name + ": /raw/sim/t_ns is not increasing at row " + std::to_string(i));
  if (s.success < -1 || s.success > 1) throw EpisodeError(name + ": success must be -1, 0 or 1");
  h5::quiet_errors();
  register_zstd_filter();
  h5::Handle file(H5Fopen(episode.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  if (!file.valid())
    throw EpisodeError(name + ": cannot open for writing: " + h5::take_error_text());
  if (h5::exists(file, path::kSim)) throw EpisodeError(name + ": already has " + path::kSim);
  try {
    h5::Handle group(h5::create_groups(file, path::kSim));
    h5::write_attr(group, "task", s.task);
    h5::write_attr(group, "layout_seed", static_cast<int64_t>(s.layout_seed));
    h5::write_attr(group, "verdict", s.verdict);
    for (const auto& [key, values] : s.geometry) h5::write_attr(group, key.c_str(), values);
    h5::write_strings(file, path::kSimObjectNames, s.object_names);
    const auto& time_spec = schema::dataset(path::kSimTime);
    const auto& pose_spec = schema::dataset(path::kSimObjectPose);
    const int64_t fill_t = 0;
    h5::Handle t(h5::create_rows(file, time_spec.path, H5T_NATIVE_INT64, {},
                                 static_cast<hsize_t>(time_spec.chunk_rows),
                                 h5::Filter::kShuffleZstd, 3, &fill_t));
    if (rows) h5::append_rows(t, H5T_NATIVE_INT64, 0, rows, s.t_ns.data());
    const double fill_pose = 0;
    std::vector<hsize_t> row;
    for (uint64_t d : schema::row_shape(pose_spec, 0, static_cast<int>(objects))) row.push_back(d);
    h5::Handle p(h5::create_rows(file, pose_spec.path, H5T_NATIVE_DOUBLE, row,
                                 static_cast<hsize_t>(pose_spec.chunk_rows),
                                 h5::Filter::kShuffleZstd, 3, &fill_pose));
    if (rows && objects) h5::append_rows(p, H5T_NATIVE_DOUBLE, 0, rows, s.object_pose.data());
    if (!s.base_pose.empty()) {
      const auto& base_spec = schema::dataset(path::kSimBasePose);
      h5::Handle b(h5::create_rows(file, base_spec.path, H5T_NATIVE_DOUBLE, {4},
                                   static_cast<hsize_t>(base_spec.chunk_rows),
                                   h5::Filter::kShuffleZstd, 3, &fill_pose));
      if (rows) h5::append_rows(b, H5T_NATIVE_DOUBLE, 0, rows, s.base_pose.data());
    }
    h5::write_attr(file, "success", static_cast<int64_t>(s.success));
  } catch (const std::exception& e) {
    throw EpisodeError(name + ": writing " + path::kSim + ": " + e.what());
  }
  if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0)
    throw EpisodeError(name + ": cannot flush /raw/sim: " + h5::take_error_text());
}

std::optional<SimState> read_sim_state(const std::filesystem::path& episode) {
  const std::string name = episode.filename().string();
  h5::quiet_errors();
  register_zstd_filter();
  h5::Handle file(H5Fopen(episode.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) throw EpisodeError(name + ": cannot open: " + h5::take_error_text());
  if (!h5::exists(file, path::kSim)) return std::nullopt;
  SimState s;
  h5::Handle group(H5Gopen2(file, path::kSim, H5P_DEFAULT));
  s.task = h5::read_attr_string(group, "task").value_or("");
  s.layout_seed = static_cast<uint64_t>(h5::read_attr_int(group, "layout_seed").value_or(0));
  s.verdict = h5::read_attr_string(group, "verdict").value_or("");
  s.success = static_cast<int>(h5::read_attr_int(file, "success").value_or(-1));
  for (const char* key : {"zone_center", "zone_half_size", "table_top_z", "rest_tolerance_m",
                          "bowl_center", "bowl_inner_radius", "bowl_height", "cup_stand"})
    if (auto v = h5::read_attr_doubles(group, key)) s.geometry.emplace_back(key, std::move(*v));
  for (const char* p : {path::kSimTime, path::kSimObjectPose, path::kSimObjectNames})
    if (!h5::exists(file, p)) throw EpisodeError(name + ": has " + path::kSim + " but no " + p);
  h5::Handle names(H5Dopen2(file, path::kSimObjectNames, H5P_DEFAULT));
  s.object_names = h5::read_strings(names);
  h5::Handle t(H5Dopen2(file, path::kSimTime, H5P_DEFAULT));
  h5::Handle p(H5Dopen2(file, path::kSimObjectPose, H5P_DEFAULT));
  const auto td = h5::dims(t), pd = h5::dims(p);
  if (td.size() != 1 || pd.size() != 3 || pd[0] != td[0] || pd[1] != s.object_names.size() ||
      pd[2] != kPoseDim)
    throw EpisodeError(name + ": " + path::kSimObjectPose +
                       " is not [S, O, 7] with S = " + std::to_string(td.empty() ? 0 : td[0]) +
                       " (t_ns) and O = " + std::to_string(s.object_names.size()) +
                       " (object_names)");
  s.t_ns.resize(td[0]);
  s.object_pose.resize(td[0] * pd[1] * kPoseDim);
  if (td[0]) {
    h5::read_rows(t, H5T_NATIVE_INT64, 0, td[0], s.t_ns.data());
    if (pd[1]) h5::read_rows(p, H5T_NATIVE_DOUBLE, 0, td[0], s.object_pose.data());
  }
  if (h5::exists(file, path::kSimBasePose)) {
    h5::Handle b(H5Dopen2(file, path::kSimBasePose, H5P_DEFAULT));
    const auto bd = h5::dims(b);
    if (bd.size() != 2 || bd[0] != td[0] || bd[1] != 4)
      throw EpisodeError(name + ": " + path::kSimBasePose +
                         " is not [S, 4] with S = " + std::to_string(td[0]) + " (t_ns)");
    s.base_pose.resize(td[0] * 4);
    if (td[0]) h5::read_rows(b, H5T_NATIVE_DOUBLE, 0, td[0], s.base_pose.data());
  }
  return s;
}

}  // namespace omnidp::dataset
