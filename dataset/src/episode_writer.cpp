#include "omnidp/dataset/episode_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "file_lock.hpp"
#include "omnidp/clock.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/frame_alignment.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/dataset/zstd_filter.hpp"

namespace omnidp::dataset {
namespace {

// Fill values mark rows that never reached the disk (recovery trims them).
constexpr int64_t kFillTime = std::numeric_limits<int64_t>::min();
constexpr int32_t kFillCount = std::numeric_limits<int32_t>::min();
constexpr int8_t kFillFlag = -1;
constexpr uint8_t kFillMask = 0;
const double kFillDouble = std::numeric_limits<double>::quiet_NaN();
const float kFillFloat = std::numeric_limits<float>::quiet_NaN();

const void* fill_value(schema::DType t) {
  switch (t) {
    case schema::DType::kInt8:
      return &kFillFlag;
    case schema::DType::kUInt8:
      return &kFillMask;
    case schema::DType::kInt32:
      return &kFillCount;
    case schema::DType::kInt64:
      return &kFillTime;
    case schema::DType::kFloat32:
      return &kFillFloat;
    case schema::DType::kFloat64:
      return &kFillDouble;
    case schema::DType::kString:
      break;
  }
  throw std::logic_error("no rows of strings");
}

hid_t native_type(schema::DType t) {
  switch (t) {
    case schema::DType::kInt8:
      return H5T_NATIVE_INT8;
    case schema::DType::kUInt8:
      return H5T_NATIVE_UINT8;
    case schema::DType::kInt32:
      return H5T_NATIVE_INT32;
    case schema::DType::kInt64:
      return H5T_NATIVE_INT64;
    case schema::DType::kFloat32:
      return H5T_NATIVE_FLOAT;
    case schema::DType::kFloat64:
      return H5T_NATIVE_DOUBLE;
    case schema::DType::kString:
      break;
  }
  throw std::logic_error("no rows of strings");
}

// One extendible dataset plus the rows appended but not yet handed to HDF5.
class Column {
 public:
  Column() = default;
  // The dataset `spec` of the format table (schema.hpp), created empty in `file`.
  Column(hid_t file, const schema::Dataset& spec, const EpisodeWriterOptions& options)
      : name_(spec.path), type_(native_type(spec.dtype)), chunk_rows_(spec.chunk_rows) {
    const auto shape = schema::row_shape(spec, options.points_per_frame);
    const std::vector<hsize_t> row_dims(shape.begin(), shape.end());
    row_bytes_ = H5Tget_size(type_);
    for (hsize_t d : row_dims) row_bytes_ *= d;
    h5::Filter filter = h5::Filter::kNone;
    int level = 0;
    switch (spec.filter) {
      case schema::Filter::kNone:
        break;
      case schema::Filter::kShuffleDeflate:
        filter = h5::Filter::kShuffleDeflate, level = 4;
        break;
      case schema::Filter::kShuffleZstd:
        filter = h5::Filter::kShuffleZstd, level = options.zstd_level;
        break;
      case schema::Filter::kPointCloud:
        filter = options.lidar_precision == LidarPrecision::kMillimetre ? h5::Filter::kScaleOffsetMm
                                                                        : h5::Filter::kShuffleZstd;
        level = options.zstd_level;
        break;
    }
    dset_ = h5::Handle(h5::create_rows(file, spec.path, type_, row_dims, chunk_rows_, filter, level,
                                       fill_value(spec.dtype)));
  }
  void push(const void* row) {
    const auto* p = static_cast<const unsigned char*>(row);
    tail_.insert(tail_.end(), p, p + row_bytes_);
    if (tail_rows() >= chunk_rows_) write();
  }
  // `failure` (shared by the episode's columns) holds the first write error: after one, nothing
  // more is written, the file keeps what it had.
  void set_failure_slot(std::string* failure) { failure_ = failure; }
  void write() {
    const hsize_t n = tail_rows();
    if (n == 0) return;
    if (failure_ && !failure_->empty()) throw EpisodeError("an earlier write failed: " + *failure_);
    try {
      h5::append_rows(dset_, type_, on_file_, n, tail_.data());
    } catch (const EpisodeError& e) {
      if (failure_) *failure_ = name_ + ": " + e.what();
      throw EpisodeError(name_ + ": " + e.what());
    }
    on_file_ += n;
    tail_.clear();
  }
  hsize_t rows() const { return on_file_ + tail_rows(); }
  hid_t id() const { return dset_; }
  void close() { dset_.reset(); }
  void abandon() { dset_.abandon(); }

 private:
  hsize_t tail_rows() const { return row_bytes_ ? tail_.size() / row_bytes_ : 0; }
  std::string name_;
  std::string* failure_ = nullptr;
  h5::Handle dset_;
  hid_t type_ = H5I_INVALID_HID;
  hsize_t chunk_rows_ = 1;
  size_t row_bytes_ = 0;
  hsize_t on_file_ = 0;
  std::vector<unsigned char> tail_;
};

constexpr hsize_t kProprioChunk = schema::kProprioChunkRows;
constexpr hsize_t kStreamChunk = schema::kStreamChunkRows;

std::string path_string(const std::filesystem::path& p) { return p.string(); }

}  // namespace

namespace {
// Root attributes the format defines itself: not free for extra use.
void check_extra_key(const std::string& key, const char* what) {
  for (const char* own :
       {"format", "format_version", "robot", "status", "success", "sim", "task", "operator",
        "notes", "episode_index", "start_time_ns", "end_time_ns", "lidar_model", "crop_radius_m",
        "points_per_frame", "created_by", "lidar_precision"})
    if (key == own || key.empty())
      throw std::invalid_argument(std::string(what) + ": '" + key + "' is not free for extra use");
}

void check_joint_names(const std::vector<std::string>& joint_names) {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (joint_names.size() != kNumJoints)
    bad("joint_names must hold the " + std::to_string(kNumJoints) + " joint names, has " +
        std::to_string(joint_names.size()));
  for (size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i].empty()) bad("joint_names[" + std::to_string(i) + "] is empty");
    for (size_t j = 0; j < i; ++j)
      if (joint_names[i] == joint_names[j]) bad("joint_names has " + joint_names[i] + " twice");
  }
}
}  // namespace

void EpisodeWriterOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  for (const auto& [key, value] : extra_attributes) check_extra_key(key, "extra_attributes");
  if (points_per_frame <= 0) bad("points_per_frame must be positive");
  if (!(crop_radius_m > 0) || !std::isfinite(crop_radius_m)) bad("crop_radius_m must be > 0");
  if (zstd_level < 1 || zstd_level > 19) bad("zstd_level must be in 1..19");
  if (flush_interval_ns <= 0 || flush_interval_ns >= 1'000'000'000)
    bad("flush_interval_ns must be in (0, 1 s) so a crash loses less than 1 s");
  if (episode_index && (*episode_index < 0 || *episode_index > 999999))
    bad("episode_index must be in 0..999999");
  for (double v : ee_offset_m)
    if (!std::isfinite(v)) bad("ee_offset_m must be finite");
}

struct EpisodeWriter::Impl {
  EpisodeWriterOptions options;
  std::vector<std::string> joint_names;  // 43, episode order
  std::filesystem::path file_path;
  int index = 0;
  h5::Handle file;
  detail::WriterLock lock;
  bool finalized = false;
  std::string compaction_error;  // why finalize() kept the uncompacted file
  std::string write_failure;     // the first failed write (full disk...): the file is left as it is
  // A file whose write failed cannot be closed cleanly by HDF5 (its cache cannot be flushed, and
  // a half-closed dataset crashes the library later): leave it open, release our lock.
  void abandon_file() {
    for (Column* c : all_columns()) c->abandon();
    file.abandon();
    lock = detail::WriterLock();
  }
  int success = -1;
  std::map<std::string, std::string>
      final_attributes;  // set_final_attribute(), written by finalize()
  int64_t start_time_ns = 0;
  int64_t last_sample_ns = std::numeric_limits<int64_t>::min();
  int64_t last_flush_steady_ns = 0;

  // /observations and /raw/lidar, one row per frame
  Column frame_t, point_cloud, num_raw, num_cropped;
  // finalize() fills these
  Column qpos, action, loco, action_weight;
  int64_t last_frame_t = std::numeric_limits<int64_t>::min();
  // /raw/proprio
  Column p_t, p_q, p_dq, p_tau, p_quat, p_gyro, p_acc, p_receive;
  int64_t last_proprio_t = std::numeric_limits<int64_t>::min();
  // /raw/command
  Column c_t, c_q, c_loco, c_weight, c_all, c_mask;
  int64_t last_command_t = std::numeric_limits<int64_t>::min();
  // /raw/teleop
  Column t_t, t_head, t_left, t_right, t_ik, t_ok, t_latency;
  int64_t last_teleop_t = std::numeric_limits<int64_t>::min();

  std::string label() const { return file_path.filename().string(); }

  void create(const std::filesystem::path& path);
  void write_all_tails();
  void flush_now();
  void fill_frame_aligned();
  std::vector<Column*> all_columns();
  void check_open(const char* what) const {
    if (finalized) throw EpisodeError(label() + ": " + what + " after finalize()");
  }
  void note_time(int64_t t) { last_sample_ns = std::max(last_sample_ns, t); }
};

std::vector<Column*> EpisodeWriter::Impl::all_columns() {
  return {&frame_t, &point_cloud,   &num_raw, &num_cropped, &qpos,     &action,
          &loco,    &action_weight, &p_t,     &p_q,         &p_dq,     &p_tau,
          &p_quat,  &p_gyro,        &p_acc,   &p_receive,   &c_t,      &c_q,
          &c_loco,  &c_weight,      &c_all,   &c_mask,      &t_t,      &t_head,
          &t_left,  &t_right,       &t_ik,    &t_ok,        &t_latency};
}

void EpisodeWriter::Impl::create(const std::filesystem::path& path) {
  h5::quiet_errors();
  register_zstd_filter();
  file_path = path;
  const std::string where = path_string(path);

  h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // SWMR needs the 1.10 file format.
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  file = h5::Handle(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl));
  if (!file.valid()) h5::fail(where + ": cannot create episode file");

  try {
    const hid_t root = file;
    h5::write_attr(root, "format", std::string(kFormatName));
    h5::write_attr(root, "format_version", static_cast<int64_t>(kFormatVersion));
    h5::write_attr(root, "robot", std::string(kRobotName));
    h5::write_attr(root, "status", std::string("writing"));
    h5::write_attr(root, "success", static_cast<int64_t>(-1));
    h5::write_attr(root, "sim", static_cast<int64_t>(options.sim ? 1 : 0));
    h5::write_attr(root, "task", options.task);
    h5::write_attr(root, "operator", options.operator_name);
    h5::write_attr(root, "notes", options.notes);
    for (const auto& [key, value] : options.extra_attributes)
      h5::write_attr(root, key.c_str(), value);
    h5::write_attr(root, "episode_index", static_cast<int64_t>(index));
    h5::write_attr(root, "start_time_ns", start_time_ns);
    h5::write_attr(root, "end_time_ns", start_time_ns);
    h5::write_attr(root, "lidar_model", std::string(kLidarModel));
    h5::write_attr(root, "crop_radius_m", options.crop_radius_m);
    h5::write_attr(root, "points_per_frame", static_cast<int64_t>(options.points_per_frame));
    h5::write_attr(root, "created_by", created_by());
    h5::write_attr(
        root, "lidar_precision",
        std::string(options.lidar_precision == LidarPrecision::kMillimetre ? "mm" : "float32"));

    auto group = [&](const char* name) {
      return h5::Handle(h5::check(H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                  where + ": create group " + name));
    };
    auto obs = group(path::kObservations);
    auto meta = group(path::kMeta);
    auto raw = group(path::kRaw);
    auto proprio = group(path::kProprio);
    auto command = group(path::kCommand);
    auto teleop = group(path::kTeleop);
    auto lidar = group(path::kLidar);

    const std::vector<std::string>& names = joint_names;
    h5::write_strings(file, path::kJointNames, names);
    h5::write_strings(file, path::kActionNames,
                      std::vector<std::string>(names.begin() + kFirstActionJoint, names.end()));

    // Every dataset of the format table, each into its column.
    const std::pair<Column*, const char*> columns[] = {
        {&frame_t, path::kFrameTime},
        {&point_cloud, path::kPointCloud},
        {&qpos, path::kQpos},
        {&action, path::kAction},
        {&loco, path::kLocoCommand},
        {&action_weight, path::kActionWeight},
        {&num_raw, path::kLidarRawPoints},
        {&num_cropped, path::kLidarCroppedPoints},
        {&p_t, path::kProprioTime},
        {&p_q, path::kProprioQ},
        {&p_dq, path::kProprioDq},
        {&p_tau, path::kProprioTau},
        {&p_quat, path::kProprioImuQuat},
        {&p_gyro, path::kProprioImuGyro},
        {&p_acc, path::kProprioImuAcc},
        {&p_receive, path::kProprioReceiveTime},
        {&c_t, path::kCommandTime},
        {&c_q, path::kCommandTarget},
        {&c_loco, path::kCommandLoco},
        {&c_weight, path::kCommandArmWeight},
        {&c_all, path::kCommandAllTargets},
        {&c_mask, path::kCommandSetMask},
        {&t_t, path::kTeleopTime},
        {&t_head, path::kTeleopHeadPose},
        {&t_left, path::kTeleopLeftWrist},
        {&t_right, path::kTeleopRightWrist},
        {&t_ik, path::kTeleopIkSolution},
        {&t_ok, path::kTeleopIkOk},
        {&t_latency, path::kTeleopLatency},
    };
    int created = 0;
    for (const schema::Dataset& spec : schema::datasets()) {
      if (spec.rows == schema::Rows::kFixed) continue;  // /meta: written above
      if (spec.rows == schema::Rows::kSim) continue;    // write_sim_state, once labelled
      bool found = false;
      for (const auto& [column, p] : columns)
        if (std::string_view(p) == spec.path) {
          *column = Column(file, spec, options);
          found = true;
          ++created;
        }
      if (!found) throw std::logic_error(std::string("episode writer: no column for ") + spec.path);
    }
    if (created != static_cast<int>(std::size(columns)))
      throw std::logic_error("episode writer: a column is not in the format table");
    for (Column* c : all_columns()) c->set_failure_slot(&write_failure);
    h5::write_attr(teleop, "frame", std::string("torso_link"));
    h5::write_attr(teleop, "ee_offset_m",
                   std::vector<double>(options.ee_offset_m.begin(), options.ee_offset_m.end()));

    h5::check_status(H5Fstart_swmr_write(file), where + ": start SWMR write");
    lock = detail::WriterLock(path);
  } catch (...) {
    for (Column* c : all_columns()) c->close();
    file.reset();
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw;
  }
  last_flush_steady_ns = monotonic_ns();
}

void EpisodeWriter::Impl::write_all_tails() {
  for (Column* c : all_columns()) c->write();
}

void EpisodeWriter::Impl::flush_now() {
  h5::quiet_errors();  // the recorder's writer thread calls HDF5 too
  write_all_tails();
  if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) {
    write_failure = "flush: " + h5::take_error_text();
    throw EpisodeError(label() + ": " + write_failure);
  }
  if (options.sync_to_disk && lock.fd() >= 0 && ::fdatasync(lock.fd()) != 0) {
    write_failure =
        std::string("fdatasync: ") + std::strerror(errno);  // the data may not be on disk
    throw EpisodeError(label() + ": " + write_failure);
  }
  last_flush_steady_ns = monotonic_ns();
}

namespace {
void sync_file(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  const int err = errno;
  if (fd >= 0) ::close(fd);
  if (!ok) throw EpisodeError(file.string() + ": fsync: " + std::strerror(err));
}

// "" when the directory's entries are on disk, else why not.
std::string sync_directory(const std::filesystem::path& dir) {
  const std::string name = dir.empty() ? "." : dir.string();
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  const int err = errno;
  if (fd >= 0) ::close(fd);
  return ok ? "" : name + ": fsync of the directory: " + std::strerror(err);
}
}  // namespace

namespace {
// Reads rows of one dataset in order, one block at a time (streaming, bounded memory).
class RowCursor {
 public:
  RowCursor(hid_t dset, size_t width, hsize_t block) : dset_(dset), width_(width), block_(block) {
    rows_ = h5::dims(dset).at(0);
  }
  const double* row(hsize_t i) {
    if (i < first_ || i >= first_ + loaded_) {
      first_ = i;
      loaded_ = std::min<hsize_t>(block_, rows_ - i);
      buf_.resize(loaded_ * width_);
      h5::read_rows(dset_, H5T_NATIVE_DOUBLE, first_, loaded_, buf_.data());
    }
    return buf_.data() + (i - first_) * width_;
  }

 private:
  hid_t dset_;
  size_t width_;
  hsize_t block_;
  hsize_t rows_ = 0, first_ = 0, loaded_ = 0;
  std::vector<double> buf_;
};

std::vector<int64_t> read_times(hid_t dset) {
  std::vector<int64_t> t(h5::dims(dset).at(0));
  h5::read_rows(dset, H5T_NATIVE_INT64, 0, t.size(), t.data());
  return t;
}
}  // namespace

void EpisodeWriter::Impl::fill_frame_aligned() {
  const std::vector<int64_t> frames = read_times(frame_t.id());
  const std::vector<int64_t> proprio_t = read_times(p_t.id());
  const std::vector<int64_t> command_t = read_times(c_t.id());
  const auto brackets = interpolation_brackets(proprio_t, frames, kMaxQposGapNs);
  const auto commands = latest_at_or_before(command_t, frames);

  RowCursor q_rows(p_q.id(), kNumJoints, kProprioChunk);
  RowCursor target_rows(c_q.id(), kNumActions, kStreamChunk);
  RowCursor loco_rows(c_loco.id(), kLocoDim, kStreamChunk);
  RowCursor weight_rows(c_weight.id(), 1, kStreamChunk);
  JointVector q_frame;
  ActionVector a_frame;
  std::array<double, kLocoDim> l_frame;
  double w_frame;
  for (size_t k = 0; k < frames.size(); ++k) {
    const auto& b = brackets[k];
    if (b.i0 < 0) {
      q_frame.fill(std::numeric_limits<double>::quiet_NaN());  // no joint state near this frame
    } else {
      // Copy row i0 first: fetching i1 may load the next block over it.
      JointVector q0;
      std::copy_n(q_rows.row(b.i0), kNumJoints, q0.begin());
      const double* q1 = q_rows.row(b.i1);
      for (int j = 0; j < kNumJoints; ++j) q_frame[j] = (1.0 - b.w) * q0[j] + b.w * q1[j];
    }
    if (commands[k] < 0) {
      // Before the first command: the measured positions, no walking, and no height commanded.
      std::copy(q_frame.begin() + kFirstActionJoint, q_frame.end(), a_frame.begin());
      l_frame = {0, 0, 0, std::numeric_limits<double>::quiet_NaN()};
      w_frame = std::numeric_limits<double>::quiet_NaN();  // nothing was sent
    } else {
      const double* a = target_rows.row(commands[k]);
      const double* l = loco_rows.row(commands[k]);
      std::copy(a, a + kNumActions, a_frame.begin());
      std::copy(l, l + kLocoDim, l_frame.begin());
      w_frame = *weight_rows.row(commands[k]);
    }
    qpos.push(q_frame.data());
    action.push(a_frame.data());
    loco.push(l_frame.data());
    action_weight.push(&w_frame);
  }
  qpos.write();
  action.write();
  loco.write();
  action_weight.write();
}

void prepare_dataset_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    throw EpisodeError(dir.string() + ": not a directory and cannot be created" +
                       (ec ? " (" + ec.message() + ")" : ""));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw EpisodeError(dir.string() + ": cannot write episodes there (" + std::strerror(errno) +
                       ")");
}

EpisodeWriter::EpisodeWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

EpisodeWriter::EpisodeWriter(const std::filesystem::path& dir, std::vector<std::string> joint_names,
                             const EpisodeWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  check_joint_names(joint_names);
  options.validate();
  impl_->options = options;
  impl_->joint_names = std::move(joint_names);
  impl_->start_time_ns = options.start_time_ns.value_or(host_time_ns());
  prepare_dataset_directory(dir);
  // Another writer may take the same index between the scan and the create: try the next one.
  for (int attempt = 0;; ++attempt) {
    impl_->index = options.episode_index.value_or(next_free_episode_index(dir));
    const auto file = dir / (episode_file_name(impl_->index) + ".partial");
    const auto final_file = dir / episode_file_name(impl_->index);
    if (std::filesystem::exists(final_file))
      throw EpisodeError(final_file.string() + ": already exists; episodes are never overwritten");
    try {
      impl_->create(file);
      return;
    } catch (const EpisodeError&) {
      if (options.episode_index || attempt >= 5 || !std::filesystem::exists(file)) throw;
    }
  }
}

std::unique_ptr<EpisodeWriter> EpisodeWriter::create_at(const std::filesystem::path& file,
                                                        std::vector<std::string> joint_names,
                                                        const EpisodeWriterOptions& options) {
  check_joint_names(joint_names);
  options.validate();
  if (!options.episode_index) throw std::invalid_argument("create_at needs options.episode_index");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->joint_names = std::move(joint_names);
  impl->index = *options.episode_index;
  impl->start_time_ns = options.start_time_ns.value_or(host_time_ns());
  impl->create(file);
  return std::unique_ptr<EpisodeWriter>(new EpisodeWriter(std::move(impl)));
}

EpisodeWriter::~EpisodeWriter() {
  if (!impl_ || impl_->finalized || !impl_->file.valid()) return;
  h5::quiet_errors();
  if (!impl_->write_failure.empty()) {
    impl_->abandon_file();
    return;
  }
  try {
    impl_->flush_now();
  } catch (...) {  // destructor: the data flushed earlier stays recoverable
  }
  for (Column* c : impl_->all_columns()) c->close();
  impl_->file.close();
}

void EpisodeWriter::append(const LidarFrame& frame) {
  Impl& m = *impl_;
  m.check_open("append(frame)");
  const size_t expected = static_cast<size_t>(m.options.points_per_frame) * 3;
  const int64_t k = static_cast<int64_t>(m.frame_t.rows());
  auto reject = [&](const std::string& why) {
    throw EpisodeError(m.label() + ": " + path::kPointCloud + " frame " + std::to_string(k) + ": " +
                       why);
  };
  if (frame.xyz.size() != expected)
    reject("has " + std::to_string(frame.xyz.size() / 3) + " points, expected " +
           std::to_string(m.options.points_per_frame));
  if (frame.t_ns <= m.last_frame_t)
    reject("time " + std::to_string(frame.t_ns) + " ns is not after the previous frame's " +
           std::to_string(m.last_frame_t) + " ns");
  // Millimetre storage rounds each coordinate by up to 0.5 mm, which may push a point just past r.
  const double r = m.options.crop_radius_m +
                   (m.options.lidar_precision == LidarPrecision::kMillimetre ? 1e-3 : 1e-9);
  const double r2 = r * r;
  for (size_t i = 0; i < expected; i += 3) {
    const float x = frame.xyz[i], y = frame.xyz[i + 1], z = frame.xyz[i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      reject("point " + std::to_string(i / 3) + " is not finite");
    if (double(x) * x + double(y) * y + double(z) * z > r2)
      reject("point " + std::to_string(i / 3) + " lies beyond crop_radius_m");
  }
  if (frame.num_raw_points < 0 || frame.num_cropped_points < 0) reject("negative point counts");
  m.point_cloud.push(frame.xyz.data());
  m.frame_t.push(&frame.t_ns);
  m.num_raw.push(&frame.num_raw_points);
  m.num_cropped.push(&frame.num_cropped_points);
  m.last_frame_t = frame.t_ns;
  m.note_time(frame.t_ns);
  poll();
}

namespace {
void check_time(const std::string& label, const char* stream, int64_t t, int64_t& last) {
  if (t < last)
    throw EpisodeError(label + ": " + stream + " time " + std::to_string(t) +
                       " ns goes back before " + std::to_string(last) + " ns");
  last = t;
}
}  // namespace

void EpisodeWriter::append(const ProprioSample& s) {
  Impl& m = *impl_;
  m.check_open("append(proprio)");
  check_time(m.label(), path::kProprioTime, s.t_ns, m.last_proprio_t);
  m.p_t.push(&s.t_ns);
  m.p_q.push(s.q.data());
  m.p_dq.push(s.dq.data());
  m.p_tau.push(s.tau.data());
  m.p_quat.push(s.imu_quat.data());
  m.p_gyro.push(s.imu_gyro.data());
  m.p_acc.push(s.imu_acc.data());
  m.p_receive.push(&s.receive_t_ns);
  m.note_time(s.t_ns);
  poll();
}

void EpisodeWriter::append(const CommandSample& s) {
  Impl& m = *impl_;
  m.check_open("append(command)");
  check_time(m.label(), path::kCommandTime, s.t_ns, m.last_command_t);
  m.c_t.push(&s.t_ns);
  m.c_q.push(s.q_target.data());
  m.c_loco.push(s.loco.as_array().data());
  m.c_weight.push(&s.arm_weight);
  m.c_all.push(s.q_target_all.data());
  m.c_mask.push(s.set_mask.data());
  m.note_time(s.t_ns);
  poll();
}

void EpisodeWriter::append(const TeleopSample& s) {
  Impl& m = *impl_;
  m.check_open("append(teleop)");
  check_time(m.label(), path::kTeleopTime, s.t_ns, m.last_teleop_t);
  const int8_t ok = s.ik_ok ? 1 : 0;
  m.t_t.push(&s.t_ns);
  m.t_head.push(s.head_pose.data());
  m.t_left.push(s.left_wrist_target.data());
  m.t_right.push(s.right_wrist_target.data());
  m.t_ik.push(s.ik_solution.data());
  m.t_ok.push(&ok);
  m.t_latency.push(s.latency_ns.data());
  m.note_time(s.t_ns);
  poll();
}

void EpisodeWriter::set_final_attribute(const std::string& key, const std::string& value) {
  check_extra_key(key, "set_final_attribute");
  impl_->final_attributes[key] = value;
}

void EpisodeWriter::set_success(int success) {
  if (success < -1 || success > 1) throw std::invalid_argument("success must be -1, 0 or 1");
  impl_->success = success;
}

void EpisodeWriter::poll() {
  Impl& m = *impl_;
  if (m.finalized) return;
  if (monotonic_ns() - m.last_flush_steady_ns >= m.options.flush_interval_ns) m.flush_now();
}

void EpisodeWriter::flush() {
  impl_->check_open("flush()");
  impl_->flush_now();
}

std::filesystem::path EpisodeWriter::finalize(const std::string& status) {
  Impl& m = *impl_;
  h5::quiet_errors();
  m.check_open("finalize()");
  if (!m.write_failure.empty())
    throw EpisodeError(m.label() + ": not finalized, an earlier write failed (" + m.write_failure +
                       ")");
  if (status != "complete" && status != "recovered")
    throw std::invalid_argument("status must be \"complete\" or \"recovered\"");
  const std::string where = m.label();
  // Everything stays in SWMR mode until the close, so a kill during finalize is recoverable too.
  m.write_all_tails();
  m.fill_frame_aligned();
  const int64_t end_ns = std::max(m.start_time_ns, m.last_sample_ns);
  h5::write_attr(m.file, "end_time_ns", end_ns);
  h5::write_attr(m.file, "success", static_cast<int64_t>(m.success));
  h5::write_attr(m.file, "status", status);
  for (const auto& [key, value] : m.final_attributes) h5::write_attr(m.file, key.c_str(), value);
  m.flush_now();
  for (Column* c : m.all_columns()) c->close();
  if (!m.file.close()) h5::fail(where + ": close");
  m.finalized = true;
  if (m.options.sync_to_disk && m.lock.fd() >= 0 && ::fsync(m.lock.fd()) != 0)
    throw EpisodeError(where + ": fsync: " + std::strerror(errno) +
                       " (the episode may not be on disk; the .partial stays)");
  // The writer lock stays until the .partial is gone: recovery must not start on it meanwhile.

  const auto final_path = m.file_path.parent_path() / episode_file_name(m.index);
  // Tail chunks rewritten at every flush leave ~40 % of a SWMR-written file unused; a copy of the
  // closed file has none. Best effort: if it fails (e.g. disk full) the original is complete.
  std::filesystem::path finished = m.file_path;
  m.compaction_error.clear();
  if (m.options.compact_on_finalize) {
    const std::filesystem::path compact = final_path.string() + ".compacting";
    try {
      h5::write_compact_copy(m.file_path.string(), compact.string());
      if (m.options.sync_to_disk) sync_file(compact);
      EpisodeReader check(compact);  // the contract holds in the copy before the original goes
      if (check.num_frames() != static_cast<int64_t>(m.frame_t.rows()) ||
          check.num_rows(Stream::kProprio) != static_cast<int64_t>(m.p_t.rows()))
        throw EpisodeError(compact.filename().string() + ": row counts differ from the original");
      finished = compact;
    } catch (const std::exception& e) {
      m.compaction_error = e.what();
      std::error_code ec;
      std::filesystem::remove(compact, ec);
    }
  }
  if (::renameat2(AT_FDCWD, finished.c_str(), AT_FDCWD, final_path.c_str(), RENAME_NOREPLACE) !=
      0) {
    const int err = errno;
    std::error_code ec;
    if (finished != m.file_path) std::filesystem::remove(finished, ec);
    m.lock = detail::WriterLock();
    throw EpisodeError(where + ": cannot rename to " + final_path.filename().string() + ": " +
                       std::strerror(err));
  }
  if (finished != m.file_path) {
    // The new name must be on disk before the only other copy goes: if that cannot be made
    // sure, the uncompacted copy stays (reported like a failed compaction).
    const std::string sync_error =
        m.options.sync_to_disk ? sync_directory(final_path.parent_path()) : "";
    if (sync_error.empty()) {
      std::error_code ec;
      std::filesystem::remove(m.file_path, ec);
    } else {
      m.compaction_error =
          sync_error + "; the uncompacted " + m.file_path.filename().string() + " is kept";
    }
  }
  m.lock = detail::WriterLock();
  m.file_path = final_path;
  return final_path;
}

const std::string& EpisodeWriter::compaction_error() const { return impl_->compaction_error; }

const std::filesystem::path& EpisodeWriter::path() const { return impl_->file_path; }
int EpisodeWriter::episode_index() const { return impl_->index; }
int64_t EpisodeWriter::num_frames() const { return static_cast<int64_t>(impl_->frame_t.rows()); }
int64_t EpisodeWriter::num_proprio() const { return static_cast<int64_t>(impl_->p_t.rows()); }
int64_t EpisodeWriter::num_commands() const { return static_cast<int64_t>(impl_->c_t.rows()); }
int64_t EpisodeWriter::num_teleop() const { return static_cast<int64_t>(impl_->t_t.rows()); }

}  // namespace omnidp::dataset
