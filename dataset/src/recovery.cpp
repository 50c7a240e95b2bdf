#include "omnidp/dataset/recovery.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "file_lock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/dataset/zstd_filter.hpp"

namespace omnidp::dataset {
namespace {

constexpr hsize_t kBlock = 1000;

// Number of leading rows actually written: rows are appended in order, so the first row that
// still holds the fill value (never written) ends the data.
hsize_t written_rows(hid_t file, const std::string& p) {
  if (!h5::exists(file, p)) return 0;
  h5::Handle d(H5Dopen2(file, p.c_str(), H5P_DEFAULT));
  if (!d.valid()) {
    h5::take_error_text();
    return 0;
  }
  const auto dims = h5::dims(d);
  if (dims.empty()) return 0;
  size_t width = 1;
  for (size_t i = 1; i < dims.size(); ++i) width *= dims[i];
  h5::Handle type(H5Dget_type(d));
  const bool is_float = H5Tget_class(type) == H5T_FLOAT;
  const size_t size = H5Tget_size(type);
  std::vector<double> fbuf;
  std::vector<int64_t> ibuf;
  for (hsize_t row0 = 0; row0 < dims[0]; row0 += kBlock) {
    const hsize_t n = std::min<hsize_t>(kBlock, dims[0] - row0);
    try {
      if (is_float) {
        fbuf.resize(n * width);
        h5::read_rows(d, H5T_NATIVE_DOUBLE, row0, n, fbuf.data());
      } else {
        ibuf.resize(n * width);
        h5::read_rows(d, H5T_NATIVE_INT64, row0, n, ibuf.data());
      }
    } catch (const EpisodeError&) {
      return row0;  // unreadable block: keep what came before it
    }
    const int64_t int_fill = size == 8   ? std::numeric_limits<int64_t>::min()
                             : size == 4 ? std::numeric_limits<int32_t>::min()
                                         : -1;
    for (hsize_t r = 0; r < n; ++r) {
      bool all_fill = true;
      for (size_t c = 0; c < width && all_fill; ++c)
        all_fill = is_float ? std::isnan(fbuf[r * width + c]) : ibuf[r * width + c] == int_fill;
      if (all_fill) return row0 + r;
    }
  }
  return dims[0];
}

// Rows every required dataset of a raw stream holds (the format table's datasets of its rows).
hsize_t stream_rows(hid_t file, schema::Rows rows) {
  hsize_t n = std::numeric_limits<hsize_t>::max();
  for (const schema::Dataset& d : schema::datasets())
    if (d.required && d.rows == rows) n = std::min(n, written_rows(file, d.path));
  return n;
}

// What recovery copies of each stream: rows every dataset of the stream holds. Of the frames,
// the datasets written as they arrive (qpos, action and loco_command are made at finalize).
hsize_t frame_rows(hid_t f) {
  return std::min({written_rows(f, path::kFrameTime), written_rows(f, path::kLidarRawPoints),
                   written_rows(f, path::kLidarCroppedPoints), written_rows(f, path::kPointCloud)});
}
hsize_t proprio_rows(hid_t f) { return stream_rows(f, schema::Rows::kProprio); }
hsize_t command_rows(hid_t f) { return stream_rows(f, schema::Rows::kCommand); }
hsize_t teleop_rows(hid_t f) { return stream_rows(f, schema::Rows::kTeleop); }

std::vector<double> read_block(hid_t file, const std::string& p, hsize_t row0, hsize_t n,
                               size_t width) {
  h5::Handle d(h5::check(H5Dopen2(file, p.c_str(), H5P_DEFAULT), "open " + p));
  std::vector<double> out(n * width);
  h5::read_rows(d, H5T_NATIVE_DOUBLE, row0, n, out.data());
  return out;
}

hsize_t rows_of(hid_t file, const std::string& p) {
  h5::Handle d(h5::check(H5Dopen2(file, p.c_str(), H5P_DEFAULT), "open " + p));
  return h5::dims(d).at(0);
}

// /raw/teleop/latency_ns rows [n × 3].
std::vector<int64_t> read_latency(hid_t file, hsize_t row0, hsize_t n) {
  h5::Handle d(
      h5::check(H5Dopen2(file, path::kTeleopLatency, H5P_DEFAULT), "open /raw/teleop/latency_ns"));
  std::vector<int64_t> out(n * 3);
  h5::read_rows(d, H5T_NATIVE_INT64, row0, n, out.data());
  return out;
}

std::vector<int64_t> read_ints(hid_t file, const std::string& p, hsize_t row0, hsize_t n) {
  h5::Handle d(h5::check(H5Dopen2(file, p.c_str(), H5P_DEFAULT), "open " + p));
  std::vector<int64_t> out(n);
  h5::read_rows(d, H5T_NATIVE_INT64, row0, n, out.data());
  return out;
}

template <size_t W>
void copy_row(const std::vector<double>& v, hsize_t r, std::array<double, W>& out) {
  std::copy_n(v.begin() + r * W, W, out.begin());
}

// The joint names the partial file holds (empty when it has none: the writer refuses that).
std::vector<std::string> joint_names_of(hid_t file) {
  if (!h5::exists(file, path::kJointNames)) return {};
  h5::Handle names(H5Dopen2(file, path::kJointNames, H5P_DEFAULT));
  return names.valid() ? h5::read_strings(names) : std::vector<std::string>{};
}

EpisodeWriterOptions options_from(hid_t file, int index) {
  EpisodeWriterOptions o;
  o.episode_index = index;
  o.task = h5::read_attr_string(file, "task").value_or("");
  o.operator_name = h5::read_attr_string(file, "operator").value_or("");
  o.notes = h5::read_attr_string(file, "notes").value_or("");
  o.sim = h5::read_attr_int(file, "sim").value_or(0) != 0;
  o.points_per_frame = static_cast<int>(
      h5::read_attr_int(file, "points_per_frame").value_or(kDefaultPointsPerFrame));
  o.crop_radius_m = h5::read_attr_double(file, "crop_radius_m").value_or(kDefaultCropRadiusM);
  if (auto t = h5::read_attr_int(file, "start_time_ns")) o.start_time_ns = *t;
  if (h5::read_attr_string(file, "lidar_precision").value_or("") == "mm")
    o.lidar_precision = LidarPrecision::kMillimetre;
  if (h5::exists(file, path::kTeleop)) {
    h5::Handle g(H5Gopen2(file, path::kTeleop, H5P_DEFAULT));
    if (auto e = h5::read_attr_doubles(g, "ee_offset_m"); e && e->size() == 3)
      std::copy(e->begin(), e->end(), o.ee_offset_m.begin());
  }
  return o;
}

}  // namespace

std::vector<std::filesystem::path> find_partial_episodes(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (is_partial_file_name(e.path().filename().string())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

namespace {
// A .partial beside the episode it already became: finalize() renames its compact copy into
// place and then deletes the .partial, recovery renames the recovered episode and then deletes
// it. A kill between the two leaves both. Recognised by equal start times and row counts
// (everything a recovery would copy is there); then the .partial goes.
std::optional<RecoveryResult> leftover_of_finished_episode(const std::filesystem::path& partial,
                                                           const std::filesystem::path& episode) {
  std::optional<EpisodeReader> done;
  try {
    done.emplace(episode);
  } catch (const std::exception&) {
    h5::take_error_text();
    return std::nullopt;
  }
  const EpisodeAttributes& b = done->attributes();
  {
    h5::Handle src(H5Fopen(partial.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT));
    if (!src.valid()) src = h5::Handle(H5Fopen(partial.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    if (!src.valid()) {
      h5::take_error_text();
      return std::nullopt;
    }
    const std::string status = h5::read_attr_string(src, "status").value_or("");
    const bool finalized = status == "complete" && b.status == "complete" &&
                           h5::read_attr_int(src, "end_time_ns") == b.end_time_ns;
    const bool recovered = status == "writing" && b.status == "recovered";
    if (!(finalized || recovered) || h5::read_attr_int(src, "start_time_ns") != b.start_time_ns ||
        static_cast<int64_t>(frame_rows(src)) != done->num_frames() ||
        static_cast<int64_t>(proprio_rows(src)) != done->num_rows(Stream::kProprio) ||
        static_cast<int64_t>(command_rows(src)) != done->num_rows(Stream::kCommand) ||
        static_cast<int64_t>(teleop_rows(src)) != done->num_rows(Stream::kTeleop))
      return std::nullopt;
  }
  RecoveryResult r;
  r.partial = partial;
  r.episode = episode;
  r.frames = done->num_frames();
  r.proprio_rows = done->num_rows(Stream::kProprio);
  r.command_rows = done->num_rows(Stream::kCommand);
  r.teleop_rows = done->num_rows(Stream::kTeleop);
  r.note = std::string("the episode was already ") +
           (b.status == "recovered" ? "recovered" : "finished") +
           "; removed the .partial left beside it";
  std::filesystem::remove(partial);
  return r;
}
}  // namespace

RecoveryResult recover_episode(const std::filesystem::path& partial) {
  h5::quiet_errors();
  register_zstd_filter();
  const std::string label = partial.filename().string();
  const auto index = parse_episode_index(label);
  if (!index || !is_partial_file_name(label))
    throw EpisodeError(partial.string() + ": not an episode_NNNNNN.h5.partial file");
  if (!std::filesystem::exists(partial)) throw EpisodeError(partial.string() + ": no such file");
  if (auto pid = detail::lock_owner(partial)) {
    if (*pid < 0)
      throw EpisodeError(
          label +
          ": a writer still holds it (it may be finishing the episode); try again once it is done");
    throw EpisodeError(label + ": still being written by process " + std::to_string(*pid) +
                       "; stop that recorder first");
  }
  const auto final_path = partial.parent_path() / episode_file_name(*index);
  if (std::filesystem::exists(final_path)) {
    if (auto done = leftover_of_finished_episode(partial, final_path)) return *done;
    throw EpisodeError(label + ": " + final_path.filename().string() +
                       " already exists; not overwriting it");
  }

  h5::Handle src(H5Fopen(partial.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT));
  if (!src.valid()) src = h5::Handle(H5Fopen(partial.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!src.valid())
    throw EpisodeError(label + ": unreadable, nothing to recover (" + h5::take_error_text() +
                       "); the writer probably died before its first flush");

  const EpisodeWriterOptions options = options_from(src, *index);
  const auto temp = partial.parent_path() / (episode_file_name(*index) + ".recovering");
  std::error_code ec;
  std::filesystem::remove(temp, ec);  // left by an interrupted recovery
  auto writer = EpisodeWriter::create_at(temp, joint_names_of(src), options);
  writer->set_success(
      static_cast<int>(std::clamp<int64_t>(h5::read_attr_int(src, "success").value_or(-1), -1, 1)));

  RecoveryResult result;
  result.partial = partial;
  // Each stream is copied on its own: a damaged row ends that stream, the others go on.
  auto guarded = [&](const char* stream, auto&& copy) {
    try {
      copy();
    } catch (const std::exception& e) {
      if (!result.note.empty()) result.note += "; ";
      result.note += std::string(stream) + " stopped early: " + e.what();
    }
  };
  guarded("frames", [&] {
    // Frames: all four per-frame datasets must hold the row.
    const hsize_t frames = frame_rows(src);
    const size_t ppf = static_cast<size_t>(options.points_per_frame);
    h5::Handle cloud(h5::check(H5Dopen2(src, path::kPointCloud, H5P_DEFAULT), "open point cloud"));
    std::vector<float> xyz(ppf * 3);
    for (hsize_t r0 = 0; r0 < frames; r0 += kBlock) {
      const hsize_t n = std::min<hsize_t>(kBlock, frames - r0);
      const auto t = read_ints(src, path::kFrameTime, r0, n);
      const auto raw = read_ints(src, path::kLidarRawPoints, r0, n);
      const auto cropped = read_ints(src, path::kLidarCroppedPoints, r0, n);
      for (hsize_t r = 0; r < n; ++r) {
        h5::read_rows(cloud, H5T_NATIVE_FLOAT, r0 + r, 1, xyz.data());
        LidarFrame f;
        f.t_ns = t[r];
        f.xyz = xyz;
        f.num_raw_points = static_cast<int32_t>(raw[r]);
        f.num_cropped_points = static_cast<int32_t>(cropped[r]);
        writer->append(f);
      }
    }
  });
  guarded("proprio", [&] {
    const hsize_t np = proprio_rows(src);
    const bool receipts =
        h5::exists(src, path::kProprioReceiveTime) && rows_of(src, path::kProprioReceiveTime) >= np;
    for (hsize_t r0 = 0; r0 < np; r0 += kBlock) {
      const hsize_t n = std::min<hsize_t>(kBlock, np - r0);
      const auto t = read_ints(src, path::kProprioTime, r0, n);
      const auto rt =
          receipts ? read_ints(src, path::kProprioReceiveTime, r0, n) : std::vector<int64_t>();
      const auto q = read_block(src, path::kProprioQ, r0, n, kNumJoints);
      const auto dq = read_block(src, path::kProprioDq, r0, n, kNumJoints);
      const auto tau = read_block(src, path::kProprioTau, r0, n, kNumJoints);
      const auto quat = read_block(src, path::kProprioImuQuat, r0, n, 4);
      const auto gyro = read_block(src, path::kProprioImuGyro, r0, n, 3);
      const auto acc = read_block(src, path::kProprioImuAcc, r0, n, 3);
      for (hsize_t r = 0; r < n; ++r) {
        ProprioSample s;
        s.t_ns = t[r];
        if (receipts) s.receive_t_ns = rt[r];
        copy_row(q, r, s.q);
        copy_row(dq, r, s.dq);
        copy_row(tau, r, s.tau);
        copy_row(quat, r, s.imu_quat);
        copy_row(gyro, r, s.imu_gyro);
        copy_row(acc, r, s.imu_acc);
        writer->append(s);
      }
    }
  });
  guarded("command", [&] {
    const hsize_t nc = command_rows(src);
    // Extras: copied when there (a file from before them has none); rows past the last complete
    // row of the contract streams are left out like theirs.
    const bool weights =
        h5::exists(src, path::kCommandArmWeight) && rows_of(src, path::kCommandArmWeight) >= nc;
    const bool all =
        h5::exists(src, path::kCommandAllTargets) && rows_of(src, path::kCommandAllTargets) >= nc &&
        h5::exists(src, path::kCommandSetMask) && rows_of(src, path::kCommandSetMask) >= nc;
    for (hsize_t r0 = 0; r0 < nc; r0 += kBlock) {
      const hsize_t n = std::min<hsize_t>(kBlock, nc - r0);
      const auto t = read_ints(src, path::kCommandTime, r0, n);
      const auto q = read_block(src, path::kCommandTarget, r0, n, kNumActions);
      const auto l = read_block(src, path::kCommandLoco, r0, n, kLocoDim);
      const auto w =
          weights ? read_block(src, path::kCommandArmWeight, r0, n, 1) : std::vector<double>();
      const auto qa = all ? read_block(src, path::kCommandAllTargets, r0, n, kNumJoints)
                          : std::vector<double>();
      const auto mask =
          all ? read_block(src, path::kCommandSetMask, r0, n, kNumJoints) : std::vector<double>();
      for (hsize_t r = 0; r < n; ++r) {
        CommandSample s;
        s.t_ns = t[r];
        copy_row(q, r, s.q_target);
        std::array<double, kLocoDim> loco;
        copy_row(l, r, loco);
        s.loco = LocoCommand::from_array(loco);
        if (weights) s.arm_weight = w[r];
        if (all) {
          copy_row(qa, r, s.q_target_all);
          for (int j = 0; j < kNumJoints; ++j) s.set_mask[j] = mask[r * kNumJoints + j] != 0;
        }
        writer->append(s);
      }
    }
  });
  guarded("teleop", [&] {
    const hsize_t nt = teleop_rows(src);
    const bool latencies =
        h5::exists(src, path::kTeleopLatency) && rows_of(src, path::kTeleopLatency) >= nt;
    for (hsize_t r0 = 0; r0 < nt; r0 += kBlock) {
      const hsize_t n = std::min<hsize_t>(kBlock, nt - r0);
      const auto t = read_ints(src, path::kTeleopTime, r0, n);
      const auto head = read_block(src, path::kTeleopHeadPose, r0, n, kPoseDim);
      const auto left = read_block(src, path::kTeleopLeftWrist, r0, n, kPoseDim);
      const auto right = read_block(src, path::kTeleopRightWrist, r0, n, kPoseDim);
      const auto ik = read_block(src, path::kTeleopIkSolution, r0, n, kIkDim);
      const auto ok = read_ints(src, path::kTeleopIkOk, r0, n);
      const auto lat = latencies ? read_latency(src, r0, n) : std::vector<int64_t>();
      for (hsize_t r = 0; r < n; ++r) {
        TeleopSample s;
        s.t_ns = t[r];
        copy_row(head, r, s.head_pose);
        copy_row(left, r, s.left_wrist_target);
        copy_row(right, r, s.right_wrist_target);
        copy_row(ik, r, s.ik_solution);
        s.ik_ok = ok[r] == 1;
        if (latencies) std::copy_n(lat.begin() + r * 3, 3, s.latency_ns.begin());
        writer->append(s);
      }
    }
  });
  src.reset();
  result.frames = writer->num_frames();
  result.proprio_rows = writer->num_proprio();
  result.command_rows = writer->num_commands();
  result.teleop_rows = writer->num_teleop();
  result.episode = writer->finalize("recovered");
  std::filesystem::remove(partial);
  return result;
}

}  // namespace omnidp::dataset
