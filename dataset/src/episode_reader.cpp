#include "omnidp/dataset/episode_reader.hpp"

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>

#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/dataset/zstd_filter.hpp"
#include "zstd_codec.hpp"

namespace omnidp::dataset {
namespace {

using schema::DType;

std::string describe_type(hid_t type) {
  const auto cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  if (cls == H5T_STRING) return "string";
  if (cls == H5T_FLOAT) return "float" + std::to_string(size * 8);
  if (cls == H5T_INTEGER)
    return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") +
           std::to_string(size * 8);
  return "class " + std::to_string(static_cast<int>(cls));
}

bool type_matches(hid_t type, DType k) {
  const auto cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  const bool is_integer = cls == H5T_INTEGER;
  const bool is_signed = is_integer && H5Tget_sign(type) != H5T_SGN_NONE;
  switch (k) {
    case DType::kInt64:
      return is_signed && size == 8;
    case DType::kInt32:
      return is_signed && size == 4;
    case DType::kInt8:
      return is_signed && size == 1;
    case DType::kUInt8:
      return is_integer && !is_signed && size == 1;
    case DType::kFloat32:
      return cls == H5T_FLOAT && size == 4;
    case DType::kFloat64:
      return cls == H5T_FLOAT && size == 8;
    case DType::kString:
      return cls == H5T_STRING;
  }
  return false;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string s = "[";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? "," : "") + std::to_string(dims[i]);
  return s + "]";
}

// "[M,4096,3]": the rows' symbol, then the row dimensions of this file.
std::string expected_shape_text(const schema::Dataset& spec, const std::vector<uint64_t>& row) {
  std::string s = "[" + std::string(schema::rows_symbol(spec.rows));
  for (const uint64_t v : row) s += (s.size() > 1 ? "," : "") + std::to_string(v);
  return s + "]";
}

const char* stream_group(Stream s) {
  switch (s) {
    case Stream::kProprio:
      return path::kProprio;
    case Stream::kCommand:
      return path::kCommand;
    case Stream::kTeleop:
      return path::kTeleop;
  }
  return "";
}

herr_t collect_dataset(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET)
    static_cast<std::vector<std::string>*>(data)->push_back(std::string("/") + name);
  return 0;
}

}  // namespace

struct EpisodeReader::Impl {
  std::filesystem::path file_path;
  std::string label;
  h5::Handle file;
  EpisodeAttributes attrs;
  std::vector<std::string> joint_names, action_names;
  std::vector<int64_t> frame_t;
  mutable std::map<std::string, h5::Handle> open_sets;

  [[noreturn]] void format_error(const std::string& what) const {
    throw FormatError(label + ": " + what);
  }

  hid_t dataset(const std::string& p) const {
    auto it = open_sets.find(p);
    if (it != open_sets.end()) return it->second;
    if (!h5::exists(file, p)) format_error(p + " is missing");
    h5::Handle d(H5Dopen2(file, p.c_str(), H5P_DEFAULT));
    if (!d.valid()) h5::fail(label + ": open " + p);
    const hid_t id = d;
    open_sets.emplace(p, std::move(d));
    return id;
  }

  void read_attributes();
  void check_datasets();
  void read_block(const std::string& p, hid_t mem_type, int64_t first, int64_t count,
                  void* out) const {
    try {
      h5::read_rows(dataset(p), mem_type, static_cast<hsize_t>(first), static_cast<hsize_t>(count),
                    out);
    } catch (const FormatError&) {
      throw;
    } catch (const EpisodeError& e) {
      throw EpisodeError(label + ": " + p + " rows " + std::to_string(first) + ".." +
                         std::to_string(first + count) + ": " + e.what());
    }
  }
};

void EpisodeReader::Impl::read_attributes() {
  const hid_t root = file;
  auto need_string = [&](const char* name) {
    auto v = h5::read_attr_string(root, name);
    if (!v) format_error(std::string("root attribute '") + name + "' is missing or not a string");
    return *v;
  };
  auto need_int = [&](const char* name) {
    auto v = h5::read_attr_int(root, name);
    if (!v) format_error(std::string("root attribute '") + name + "' is missing or not an integer");
    return *v;
  };
  attrs.format = need_string("format");
  if (attrs.format != kFormatName)
    format_error("root attribute 'format' is \"" + attrs.format + "\", expected \"" +
                 std::string(kFormatName) + "\" (not an omnidp episode)");
  attrs.format_version = need_int("format_version");
  if (attrs.format_version != kFormatVersion)
    format_error("format_version " + std::to_string(attrs.format_version) +
                 " is not supported; this reader knows version " + std::to_string(kFormatVersion));
  attrs.robot = need_string("robot");
  attrs.status = need_string("status");
  if (attrs.status != "complete" && attrs.status != "recovered")
    format_error(
        "root attribute 'status' is \"" + attrs.status +
        "\", expected \"complete\" or \"recovered\" (run 'omnidp recover' on partial files)");
  attrs.success = static_cast<int>(need_int("success"));
  if (attrs.success < -1 || attrs.success > 1)
    format_error("root attribute 'success' is " + std::to_string(attrs.success) +
                 ", expected -1, 0 or 1");
  attrs.sim = need_int("sim") != 0;
  attrs.task = need_string("task");
  attrs.operator_name = need_string("operator");
  attrs.notes = h5::read_attr_string(root, "notes").value_or("");
  attrs.lidar_input = h5::read_attr_string(root, "lidar_input").value_or("");
  attrs.imported_from = h5::read_attr_string(root, "imported_from").value_or("");
  attrs.missing = h5::read_attr_string(root, "missing").value_or("");
  attrs.episode_index = static_cast<int>(need_int("episode_index"));
  attrs.start_time_ns = need_int("start_time_ns");
  attrs.end_time_ns = need_int("end_time_ns");
  attrs.lidar_model = need_string("lidar_model");
  auto radius = h5::read_attr_double(root, "crop_radius_m");
  if (!radius) format_error("root attribute 'crop_radius_m' is missing or not a number");
  attrs.crop_radius_m = *radius;
  attrs.points_per_frame = static_cast<int>(need_int("points_per_frame"));
  if (attrs.points_per_frame <= 0)
    format_error("root attribute 'points_per_frame' is " + std::to_string(attrs.points_per_frame));
  attrs.created_by = need_string("created_by");
  attrs.lidar_precision = h5::read_attr_string(root, "lidar_precision").value_or("");
}

void EpisodeReader::Impl::check_datasets() {
  // The row count of each symbol (M, N, K, J) -> (value, first path with it).
  std::map<schema::Rows, std::pair<uint64_t, std::string>> lengths;
  for (const schema::Dataset& spec : schema::datasets()) {
    if (!spec.required) continue;  // extras: absent from older files
    const std::string p = spec.path;
    const hid_t d = dataset(p);
    h5::Handle type(H5Dget_type(d));
    if (!type_matches(type, spec.dtype))
      format_error(p + " has dtype " + describe_type(type) + ", expected " +
                   std::string(schema::dtype_name(spec.dtype)));
    const auto dims = h5::dims(d);
    const bool has_rows = spec.rows != schema::Rows::kFixed;
    const auto row = schema::row_shape(spec, attrs.points_per_frame);
    bool ok = dims.size() == row.size() + (has_rows ? 1 : 0);
    for (size_t i = 0; ok && i < row.size(); ++i)
      if (dims[i + (has_rows ? 1 : 0)] != row[i]) ok = false;
    if (!ok)
      format_error(p + " has shape " + shape_text(dims) + ", expected " +
                   expected_shape_text(spec, row));
    if (!has_rows) continue;
    auto [it, inserted] = lengths.emplace(spec.rows, std::make_pair(dims[0], p));
    if (!inserted && it->second.first != dims[0])
      format_error(p + " has " + std::to_string(dims[0]) + " rows but " + it->second.second +
                   " has " + std::to_string(it->second.first) + " (both are " +
                   std::string(schema::rows_symbol(spec.rows)) + ")");
  }
  joint_names = h5::read_strings(dataset(path::kJointNames));
  action_names = h5::read_strings(dataset(path::kActionNames));
  for (int i = 0; i < kNumActions; ++i)
    if (action_names[i] != joint_names[kFirstActionJoint + i])
      format_error(std::string(path::kActionNames) + "[" + std::to_string(i) + "] is \"" +
                   action_names[i] + "\", expected joint_names[" +
                   std::to_string(kFirstActionJoint + i) + "] \"" +
                   joint_names[kFirstActionJoint + i] + "\"");
  frame_t.resize(h5::dims(dataset(path::kFrameTime))[0]);
  read_block(path::kFrameTime, H5T_NATIVE_INT64, 0, static_cast<int64_t>(frame_t.size()),
             frame_t.data());
  for (size_t k = 1; k < frame_t.size(); ++k)
    if (frame_t[k] <= frame_t[k - 1])
      format_error(std::string(path::kFrameTime) + " is not strictly increasing at frame " +
                   std::to_string(k));
}

EpisodeReader::EpisodeReader(const std::filesystem::path& file) : impl_(std::make_unique<Impl>()) {
  h5::quiet_errors();
  register_zstd_filter();
  Impl& m = *impl_;
  m.file_path = file;
  m.label = file.filename().string();
  if (!std::filesystem::exists(file)) throw EpisodeError(file.string() + ": no such file");
  if (H5Fis_hdf5(file.c_str()) <= 0) {
    h5::take_error_text();
    throw EpisodeError(m.label + ": not an HDF5 file");
  }
  m.file = h5::Handle(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!m.file.valid()) {
    const std::string why = h5::take_error_text();
    std::string hint;
    if (file.string().ends_with(".partial") ||
        why.find("already open for write") != std::string::npos)
      hint = " (an unfinished episode: run 'omnidp recover' on it)";
    throw EpisodeError(m.label + ": cannot open: " + why + hint);
  }
  m.read_attributes();
  m.check_datasets();
}

EpisodeReader::~EpisodeReader() = default;
EpisodeReader::EpisodeReader(EpisodeReader&&) noexcept = default;
EpisodeReader& EpisodeReader::operator=(EpisodeReader&&) noexcept = default;

const std::filesystem::path& EpisodeReader::path() const { return impl_->file_path; }
const EpisodeAttributes& EpisodeReader::attributes() const { return impl_->attrs; }
const std::vector<std::string>& EpisodeReader::joint_names() const { return impl_->joint_names; }
const std::vector<std::string>& EpisodeReader::action_names() const { return impl_->action_names; }
int64_t EpisodeReader::num_frames() const { return static_cast<int64_t>(impl_->frame_t.size()); }
const std::vector<int64_t>& EpisodeReader::frame_times() const { return impl_->frame_t; }

void EpisodeReader::read_points(int64_t k, std::span<float> xyz) const {
  if (k < 0 || k >= num_frames())
    throw std::out_of_range(impl_->label + ": frame " + std::to_string(k) + " of " +
                            std::to_string(num_frames()));
  if (xyz.size() != static_cast<size_t>(impl_->attrs.points_per_frame) * 3)
    throw std::invalid_argument("read_points: buffer must hold points_per_frame * 3 floats");
  impl_->read_block(path::kPointCloud, H5T_NATIVE_FLOAT, k, 1, xyz.data());
}

bool EpisodeReader::fast_point_chunks() const {
  const hid_t d = impl_->dataset(path::kPointCloud);
  h5::Handle type(H5Dget_type(d));
  if (H5Tequal(type, H5T_NATIVE_FLOAT) <= 0) return false;
  h5::Handle dcpl(H5Dget_create_plist(d));
  if (H5Pget_layout(dcpl) != H5D_CHUNKED) return false;
  hsize_t chunk[3] = {0, 0, 0};
  if (H5Pget_chunk(dcpl, 3, chunk) != 3 || chunk[0] != 1 ||
      chunk[1] != static_cast<hsize_t>(impl_->attrs.points_per_frame) || chunk[2] != 3)
    return false;
  if (H5Pget_nfilters(dcpl) != 2) return false;
  unsigned flags = 0, cd[8];
  size_t n = 8;
  const H5Z_filter_t f0 = H5Pget_filter2(dcpl, 0, &flags, &n, cd, 0, nullptr, nullptr);
  n = 8;
  const H5Z_filter_t f1 = H5Pget_filter2(dcpl, 1, &flags, &n, cd, 0, nullptr, nullptr);
  return f0 == H5Z_FILTER_SHUFFLE && f1 == kZstdFilterId;
}

StoredPointChunk EpisodeReader::read_point_chunk(int64_t k) const {
  if (k < 0 || k >= num_frames())
    throw std::out_of_range(impl_->label + ": frame " + std::to_string(k) + " of " +
                            std::to_string(num_frames()));
  const hid_t d = impl_->dataset(path::kPointCloud);
  const hsize_t offset[3] = {static_cast<hsize_t>(k), 0, 0};
  hsize_t size = 0;
  if (H5Dget_chunk_storage_size(d, offset, &size) < 0 || size == 0)
    throw FormatError(impl_->label + ": " + path::kPointCloud + " frame " + std::to_string(k) +
                      ": chunk missing");
  StoredPointChunk c;
  c.bytes.resize(size);
  if (H5Dread_chunk(d, H5P_DEFAULT, offset, &c.filter_mask, c.bytes.data()) < 0)
    h5::fail(impl_->label + ": " + path::kPointCloud + " frame " + std::to_string(k) +
             ": read chunk");
  return c;
}

void decode_point_chunk(const StoredPointChunk& c, std::span<float> xyz) {
  const size_t nbytes = xyz.size() * sizeof(float);
  thread_local std::vector<uint8_t> shuffled;
  const bool zstd_applied = (c.filter_mask & 2u) == 0, shuffle_applied = (c.filter_mask & 1u) == 0;
  const uint8_t* src = c.bytes.data();
  if (zstd_applied) {
    // The filter's per-thread context, freed with the thread (export workers come and go).
    ZSTD_DCtx* dctx = detail::thread_dctx();
    if (!dctx) throw FormatError("point chunk: zstd: no memory for a decompression context");
    shuffled.resize(nbytes);
    const size_t n =
        ZSTD_decompressDCtx(dctx, shuffled.data(), nbytes, c.bytes.data(), c.bytes.size());
    if (ZSTD_isError(n) || n != nbytes)
      throw FormatError(std::string("point chunk: zstd: ") +
                        (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size"));
    src = shuffled.data();
  } else if (c.bytes.size() != nbytes) {
    throw FormatError("point chunk: " + std::to_string(c.bytes.size()) + " bytes, expected " +
                      std::to_string(nbytes));
  }
  auto* out = reinterpret_cast<uint8_t*>(xyz.data());
  if (!shuffle_applied) {
    std::memcpy(out, src, nbytes);
    return;
  }
  // HDF5 shuffle: all first bytes, then all second bytes, ... (little-endian floats).
  const size_t count = xyz.size();
  const uint8_t *p0 = src, *p1 = src + count, *p2 = src + 2 * count, *p3 = src + 3 * count;
  for (size_t i = 0; i < count; ++i) {
    const uint32_t v =
        uint32_t{p0[i]} | uint32_t{p1[i]} << 8 | uint32_t{p2[i]} << 16 | uint32_t{p3[i]} << 24;
    std::memcpy(out + 4 * i, &v, 4);
  }
}

std::vector<uint8_t> shuffle_zstd_frame(StoredPointChunk c, size_t floats, int level) {
  if (c.filter_mask == 0) return std::move(c.bytes);  // shuffle, then zstd: as stored
  std::vector<float> xyz(floats);
  decode_point_chunk(c, xyz);
  const size_t nbytes = floats * sizeof(float);
  std::vector<uint8_t> shuffled(nbytes);
  const auto* in = reinterpret_cast<const uint8_t*>(xyz.data());
  for (size_t i = 0; i < floats; ++i)
    for (size_t b = 0; b < 4; ++b) shuffled[b * floats + i] = in[4 * i + b];
  std::vector<uint8_t> out(ZSTD_compressBound(nbytes));
  const size_t n = ZSTD_compress(out.data(), out.size(), shuffled.data(), nbytes, level);
  if (ZSTD_isError(n)) throw FormatError(std::string("point chunk: zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

Frame EpisodeReader::frame(int64_t k) const {
  Frame f;
  f.xyz.resize(static_cast<size_t>(impl_->attrs.points_per_frame) * 3);
  read_points(k, f.xyz);
  f.t_ns = impl_->frame_t[k];
  impl_->read_block(path::kQpos, H5T_NATIVE_DOUBLE, k, 1, f.qpos.data());
  impl_->read_block(path::kAction, H5T_NATIVE_DOUBLE, k, 1, f.action.data());
  std::array<double, kLocoDim> loco;
  impl_->read_block(path::kLocoCommand, H5T_NATIVE_DOUBLE, k, 1, loco.data());
  f.loco = LocoCommand::from_array(loco);
  impl_->read_block(path::kLidarRawPoints, H5T_NATIVE_INT32, k, 1, &f.num_raw_points);
  impl_->read_block(path::kLidarCroppedPoints, H5T_NATIVE_INT32, k, 1, &f.num_cropped_points);
  return f;
}

namespace {
std::pair<int64_t, int64_t> range_of(const std::vector<int64_t>& t, int64_t t0, int64_t t1) {
  const auto a = std::lower_bound(t.begin(), t.end(), t0) - t.begin();
  const auto b = std::lower_bound(t.begin(), t.end(), std::max(t0, t1)) - t.begin();
  return {a, b};
}
}  // namespace

std::pair<int64_t, int64_t> EpisodeReader::frames_in(int64_t t0_ns, int64_t t1_ns) const {
  return range_of(impl_->frame_t, t0_ns, t1_ns);
}

int64_t EpisodeReader::num_rows(Stream stream) const {
  return static_cast<int64_t>(
      h5::dims(impl_->dataset(std::string(stream_group(stream)) + "/t_ns"))[0]);
}

std::vector<int64_t> EpisodeReader::stream_times(Stream stream) const {
  std::vector<int64_t> t(num_rows(stream));
  impl_->read_block(std::string(stream_group(stream)) + "/t_ns", H5T_NATIVE_INT64, 0,
                    static_cast<int64_t>(t.size()), t.data());
  return t;
}

std::pair<int64_t, int64_t> EpisodeReader::rows_in(Stream stream, int64_t t0_ns,
                                                   int64_t t1_ns) const {
  return range_of(stream_times(stream), t0_ns, t1_ns);
}

namespace {
void check_rows(const std::string& label, const char* what, int64_t first, int64_t count,
                int64_t n) {
  if (first < 0 || count < 0 || first + count > n)
    throw std::out_of_range(label + ": " + what + " rows " + std::to_string(first) + ".." +
                            std::to_string(first + count) + " outside [0, " + std::to_string(n) +
                            ")");
}
}  // namespace

std::vector<ProprioSample> EpisodeReader::read_proprio(int64_t first, int64_t count) const {
  check_rows(impl_->label, path::kProprio, first, count, num_rows(Stream::kProprio));
  std::vector<ProprioSample> out(count);
  if (count == 0) return out;
  std::vector<int64_t> t(count);
  impl_->read_block(path::kProprioTime, H5T_NATIVE_INT64, first, count, t.data());
  auto fill = [&](const char* name, size_t width, auto member) {
    const auto v = read_doubles(name, first, count);
    for (int64_t i = 0; i < count; ++i)
      std::copy_n(v.begin() + i * width, width, (out[i].*member).begin());
  };
  fill(path::kProprioQ, kNumJoints, &ProprioSample::q);
  fill(path::kProprioDq, kNumJoints, &ProprioSample::dq);
  fill(path::kProprioTau, kNumJoints, &ProprioSample::tau);
  fill(path::kProprioImuQuat, 4, &ProprioSample::imu_quat);
  fill(path::kProprioImuGyro, 3, &ProprioSample::imu_gyro);
  fill(path::kProprioImuAcc, 3, &ProprioSample::imu_acc);
  for (int64_t i = 0; i < count; ++i) out[i].t_ns = t[i];
  if (h5::exists(impl_->file, path::kProprioReceiveTime)) {
    std::vector<int64_t> rt(count);
    impl_->read_block(path::kProprioReceiveTime, H5T_NATIVE_INT64, first, count, rt.data());
    for (int64_t i = 0; i < count; ++i) out[i].receive_t_ns = rt[i];
  }
  return out;
}

std::vector<CommandSample> EpisodeReader::read_commands(int64_t first, int64_t count) const {
  check_rows(impl_->label, path::kCommand, first, count, num_rows(Stream::kCommand));
  std::vector<CommandSample> out(count);
  if (count == 0) return out;
  std::vector<int64_t> t(count);
  impl_->read_block(path::kCommandTime, H5T_NATIVE_INT64, first, count, t.data());
  const auto q = read_doubles(path::kCommandTarget, first, count);
  const auto l = read_doubles(path::kCommandLoco, first, count);
  // The weight is an extra: files from before it was recorded leave it NaN (unknown).
  std::vector<double> w;
  if (h5::exists(impl_->file, path::kCommandArmWeight))
    w = read_doubles(path::kCommandArmWeight, first, count);
  std::vector<double> all, mask;
  if (h5::exists(impl_->file, path::kCommandAllTargets) &&
      h5::exists(impl_->file, path::kCommandSetMask)) {
    all = read_doubles(path::kCommandAllTargets, first, count);
    mask = read_doubles(path::kCommandSetMask, first, count);
  }
  for (int64_t i = 0; i < count; ++i) {
    out[i].t_ns = t[i];
    std::copy_n(q.begin() + i * kNumActions, kNumActions, out[i].q_target.begin());
    out[i].loco = {l[i * kLocoDim], l[i * kLocoDim + 1], l[i * kLocoDim + 2], l[i * kLocoDim + 3]};
    if (!w.empty()) out[i].arm_weight = w[i];
    if (!all.empty()) {
      std::copy_n(all.begin() + i * kNumJoints, kNumJoints, out[i].q_target_all.begin());
      for (int j = 0; j < kNumJoints; ++j) out[i].set_mask[j] = mask[i * kNumJoints + j] != 0;
    }
  }
  return out;
}

std::vector<TeleopSample> EpisodeReader::read_teleop(int64_t first, int64_t count) const {
  check_rows(impl_->label, path::kTeleop, first, count, num_rows(Stream::kTeleop));
  std::vector<TeleopSample> out(count);
  if (count == 0) return out;
  std::vector<int64_t> t(count);
  std::vector<int8_t> ok(count);
  impl_->read_block(path::kTeleopTime, H5T_NATIVE_INT64, first, count, t.data());
  impl_->read_block(path::kTeleopIkOk, H5T_NATIVE_INT8, first, count, ok.data());
  auto fill = [&](const char* name, size_t width, auto member) {
    const auto v = read_doubles(name, first, count);
    for (int64_t i = 0; i < count; ++i)
      std::copy_n(v.begin() + i * width, width, (out[i].*member).begin());
  };
  fill(path::kTeleopHeadPose, kPoseDim, &TeleopSample::head_pose);
  fill(path::kTeleopLeftWrist, kPoseDim, &TeleopSample::left_wrist_target);
  fill(path::kTeleopRightWrist, kPoseDim, &TeleopSample::right_wrist_target);
  fill(path::kTeleopIkSolution, kIkDim, &TeleopSample::ik_solution);
  for (int64_t i = 0; i < count; ++i) {
    out[i].t_ns = t[i];
    out[i].ik_ok = ok[i] == 1;
  }
  // Extra dataset, absent from files of other writers.
  if (h5::exists(impl_->file, path::kTeleopLatency)) {
    std::vector<int64_t> lat(count * 3);
    impl_->read_block(path::kTeleopLatency, H5T_NATIVE_INT64, first, count, lat.data());
    for (int64_t i = 0; i < count; ++i)
      std::copy_n(lat.begin() + i * 3, 3, out[i].latency_ns.begin());
  }
  return out;
}

bool EpisodeReader::has_dataset(const std::string& p) const { return h5::exists(impl_->file, p); }

std::vector<double> EpisodeReader::read_doubles(const std::string& p, int64_t first,
                                                int64_t count) const {
  const auto dims = h5::dims(impl_->dataset(p));
  if (dims.empty()) throw EpisodeError(impl_->label + ": " + p + " is a scalar");
  check_rows(impl_->label, p.c_str(), first, count, static_cast<int64_t>(dims[0]));
  size_t width = 1;
  for (size_t i = 1; i < dims.size(); ++i) width *= dims[i];
  std::vector<double> out(static_cast<size_t>(count) * width);
  impl_->read_block(p, H5T_NATIVE_DOUBLE, first, count, out.data());
  return out;
}

std::vector<uint64_t> EpisodeReader::shape(const std::string& p) const {
  const auto d = h5::dims(impl_->dataset(p));
  return {d.begin(), d.end()};
}

std::vector<DatasetStorage> EpisodeReader::storage() const {
  std::vector<std::string> paths;
  H5Ovisit(impl_->file, H5_INDEX_NAME, H5_ITER_NATIVE, collect_dataset, &paths);
  std::vector<DatasetStorage> out;
  for (const auto& p : paths) {
    const hid_t d = impl_->dataset(p);
    h5::Handle type(H5Dget_type(d));
    h5::Handle space(H5Dget_space(d));
    DatasetStorage s;
    s.path = p;
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    // Variable-length strings: count the pointer-sized handles, close enough for a ratio.
    s.logical_bytes = static_cast<uint64_t>(n > 0 ? n : 0) * H5Tget_size(type);
    s.stored_bytes = H5Dget_storage_size(d);
    out.push_back(s);
  }
  return out;
}

RowBlocks::RowBlocks(const EpisodeReader& reader, std::string dataset, int64_t rows, int64_t block)
    : reader_(reader),
      dataset_(std::move(dataset)),
      rows_(rows),
      block_(std::max<int64_t>(1, block)) {
  const auto shape = reader_.shape(dataset_);
  for (size_t d = 1; d < shape.size(); ++d) width_ *= shape[d];
}

const double* RowBlocks::row(int64_t i) {
  if (i < first_ || i >= first_ + loaded_) {
    first_ = i;
    loaded_ = std::min(block_, rows_ - i);
    buf_ = reader_.read_doubles(dataset_, first_, loaded_);
  }
  return buf_.data() + (i - first_) * static_cast<int64_t>(width_);
}

}  // namespace omnidp::dataset
