#include "omnidp/converters/export.hpp"

#include <hdf5.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "omnidp/converters/zarr_array.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/frame_alignment.hpp"

namespace omnidp::converters {

namespace {

enum class Source { kQpos, kAction, kLoco };
struct Part {
  Source source;
  int first, count;
};

std::vector<Part> parse_spec(const std::string& spec, bool action) {
  std::vector<Part> parts;
  std::stringstream ss(spec);
  std::string p;
  while (std::getline(ss, p, ',')) {
    if (p == "loco")
      parts.push_back({Source::kLoco, 0, g1::kLocoDim});
    else if (p == "loco_velocity")
      parts.push_back({Source::kLoco, 0, 3});
    else if (!action && p == "qpos")
      parts.push_back({Source::kQpos, 0, g1::kNumJoints});
    else if (!action && p == "upper")
      parts.push_back({Source::kQpos, g1::kFirstUpperBodyJoint, g1::kNumUpperBody});
    else if (!action && p == "arms")
      parts.push_back({Source::kQpos, g1::kFirstLeftArm, g1::kNumArmTargets});
    else if (!action && p == "hands")
      parts.push_back({Source::kQpos, g1::kFirstLeftHand, g1::kNumHandTargets});
    else if (action && p == "upper")
      parts.push_back({Source::kAction, 0, g1::kNumUpperBody});
    else if (action && p == "arms")
      parts.push_back({Source::kAction, 0, g1::kNumArmTargets});
    else if (action && p == "hands")
      parts.push_back({Source::kAction, g1::kNumArmTargets, g1::kNumHandTargets});
    else
      throw std::invalid_argument(std::string(action ? "--action" : "--state") +
                                  ": unknown part '" + p + "' (use " +
                                  (action ? "upper, arms, hands, loco, loco_velocity"
                                          : "qpos, upper, arms, hands, loco, loco_velocity") +
                                  ")");
  }
  if (parts.empty())
    throw std::invalid_argument(std::string(action ? "--action" : "--state") + " is empty");
  return parts;
}

// Frame-aligned vectors of one episode, assembled from a spec.
std::vector<double> assemble(const std::vector<Part>& parts, const std::vector<double>& qpos,
                             const std::vector<double>& action, const std::vector<double>& loco,
                             int64_t frames) {
  int width = 0;
  for (const Part& p : parts) width += p.count;
  std::vector<double> out(static_cast<size_t>(frames) * width);
  for (int64_t k = 0; k < frames; ++k) {
    double* row = &out[k * width];
    for (const Part& p : parts) {
      const double* src = p.source == Source::kQpos     ? &qpos[k * 43]
                          : p.source == Source::kAction ? &action[k * 28]
                                                        : &loco[k * 4];
      std::copy_n(src + p.first, p.count, row);
      row += p.count;
    }
  }
  return out;
}

// Velocities at frame time: raw dq interpolated like qpos (NaN where qpos is: never exported).
std::vector<double> qvel_at_frames(const dataset::EpisodeReader& r) {
  const auto& ft = r.frame_times();
  const auto pt = r.stream_times(dataset::Stream::kProprio);
  std::vector<double> out(ft.size() * 43, std::numeric_limits<double>::quiet_NaN());
  if (pt.empty()) return out;
  const auto brackets = dataset::interpolation_brackets(pt, ft, dataset::kMaxQposGapNs);
  dataset::RowBlocks dq(r, dataset::path::kProprioDq, static_cast<int64_t>(pt.size()), 4096);
  for (size_t k = 0; k < ft.size(); ++k) {
    const auto& b = brackets[k];
    if (b.i0 < 0) continue;
    std::array<double, 43> d0;
    std::copy_n(dq.row(b.i0), 43, d0.begin());  // before row(i1) may load the next block
    const double* d1 = dq.row(b.i1);
    for (int j = 0; j < 43; ++j) out[k * 43 + j] = (1 - b.w) * d0[j] + b.w * d1[j];
  }
  return out;
}

// A few worker threads with a bounded backlog; the first error is rethrown by wait().
class Workers {
 public:
  explicit Workers(int n) {
    for (int i = 0; i < n; ++i) threads_.emplace_back([this] { loop(); });
    limit_ = static_cast<size_t>(2 * n);
  }
  ~Workers() {
    {
      std::lock_guard lock(m_);
      quit_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) t.join();
  }
  void submit(std::function<void()> task) {
    std::unique_lock lock(m_);
    space_.wait(lock, [&] { return tasks_.size() < limit_ || error_; });
    if (error_) std::rethrow_exception(error_);
    tasks_.push_back(std::move(task));
    cv_.notify_one();
  }
  void wait() {
    std::unique_lock lock(m_);
    done_.wait(lock, [&] { return (tasks_.empty() && running_ == 0) || error_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::unique_lock lock(m_);
    for (;;) {
      cv_.wait(lock, [&] { return quit_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      auto task = std::move(tasks_.front());
      tasks_.pop_front();
      ++running_;
      space_.notify_one();
      lock.unlock();
      try {
        task();
      } catch (...) {
        std::lock_guard g(m_);
        if (!error_) error_ = std::current_exception();
      }
      lock.lock();
      --running_;
      done_.notify_all();
      space_.notify_all();
    }
  }
  std::mutex m_;
  std::condition_variable cv_, space_, done_;
  std::deque<std::function<void()>> tasks_;
  std::vector<std::thread> threads_;
  size_t limit_ = 2, running_ = 0;
  bool quit_ = false;
  std::exception_ptr error_;
};

// The output exists only when complete: written under NAME.partial, renamed at the end.
class PartialOutput {
 public:
  PartialOutput(const std::filesystem::path& out, bool force)
      : out_(normalized(out)),
        partial_(out_.parent_path() / (out_.filename().string() + ".partial")) {
    std::error_code ec;
    if (std::filesystem::exists(out_, ec) && !force)
      throw std::runtime_error(out_.string() + " exists (use --force to replace it)");
    std::filesystem::remove_all(partial_, ec);
  }
  ~PartialOutput() {
    if (!committed_) {
      std::error_code ec;
      std::filesystem::remove_all(partial_, ec);
    }
  }
  const std::filesystem::path& path() const { return partial_; }
  const std::filesystem::path& output() const { return out_; }
  // "out/" and "out" are the same output: drop trailing separators and "." parts.
  static std::filesystem::path normalized(const std::filesystem::path& p) {
    std::filesystem::path n = std::filesystem::absolute(p).lexically_normal();
    if (n.filename().empty()) n = n.parent_path();
    return n;
  }
  void commit() {
    std::error_code ec;
    std::filesystem::remove_all(out_, ec);
    std::filesystem::rename(partial_, out_, ec);
    if (ec)
      throw std::runtime_error(out_.string() +
                               ": cannot move the finished export into place: " + ec.message());
    committed_ = true;
  }

 private:
  std::filesystem::path out_, partial_;
  bool committed_ = false;
};

// --- HDF5 output helpers (ACT, robomimic) ---
struct H5 {
  hid_t id = -1;
  explicit H5(hid_t i, const std::string& what) : id(i) {
    if (id < 0)
      throw std::runtime_error("HDF5: " + what + " failed: " + dataset::take_hdf5_error_text());
  }
  H5(const H5&) = delete;
  ~H5() {
    if (id < 0) return;
    switch (H5Iget_type(id)) {
      case H5I_FILE:
        H5Fclose(id);
        break;
      case H5I_GROUP:
        H5Gclose(id);
        break;
      case H5I_DATASET:
        H5Dclose(id);
        break;
      case H5I_DATASPACE:
        H5Sclose(id);
        break;
      case H5I_DATATYPE:
        H5Tclose(id);
        break;
      case H5I_ATTR:
        H5Aclose(id);
        break;
      case H5I_GENPROP_LST:
        H5Pclose(id);
        break;
      default:
        break;
    }
  }
  operator hid_t() const { return id; }
};

void h5_check(herr_t e, const std::string& what) {
  if (e < 0)
    throw std::runtime_error("HDF5: " + what + " failed: " + dataset::take_hdf5_error_text());
}

H5 group(hid_t parent, const std::string& name) {
  H5 lcpl(H5Pcreate(H5P_LINK_CREATE), "link plist");
  H5Pset_create_intermediate_group(lcpl, 1);
  return H5(H5Gcreate2(parent, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT),
            "create group " + name);
}

void write_matrix(hid_t parent, const std::string& name, hid_t type, const void* data,
                  std::vector<hsize_t> dims) {
  H5 space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace");
  H5 lcpl(H5Pcreate(H5P_LINK_CREATE), "link plist");
  H5Pset_create_intermediate_group(lcpl, 1);
  H5 d(H5Dcreate2(parent, name.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT),
       "create " + name);
  if (dims.empty() || dims[0] > 0)
    h5_check(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

template <typename T>
void write_attr(hid_t obj, const char* name, hid_t type, T value) {
  H5 space(H5Screate(H5S_SCALAR), "scalar");
  H5 a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
       std::string("attribute ") + name);
  h5_check(H5Awrite(a, type, &value), std::string("write attribute ") + name);
}

void write_string_attr(hid_t obj, const char* name, const std::string& value) {
  H5 type(H5Tcopy(H5T_C_S1), "string type");
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H5 space(H5Screate(H5S_SCALAR), "scalar");
  H5 a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
       std::string("attribute ") + name);
  const char* p = value.c_str();
  h5_check(H5Awrite(a, type, &p), std::string("write attribute ") + name);
}

// numpy bool as h5py stores it (an int8 enum FALSE/TRUE): ACT reads root.attrs['sim'].
void write_bool_attr(hid_t obj, const char* name, bool value) {
  H5 type(H5Tenum_create(H5T_NATIVE_INT8), "bool type");
  int8_t f = 0, t = 1;
  H5Tenum_insert(type, "FALSE", &f);
  H5Tenum_insert(type, "TRUE", &t);
  write_attr<int8_t>(obj, name, type, value ? 1 : 0);
}

// The frames of one episode that are exported: [first, first + count).
struct Span {
  int64_t first = 0, count = 0;
};

// The frames whose joints were measured: a joint-state row within kMaxQposGapNs on both sides
// (docs/format.md; files written before that rule interpolated across such silences, and are
// judged by the raw times, not by their qpos).
std::vector<bool> measured_frames(const dataset::EpisodeReader& r) {
  const auto pt = r.stream_times(dataset::Stream::kProprio);
  const auto b = dataset::interpolation_brackets(pt, r.frame_times(), dataset::kMaxQposGapNs);
  std::vector<bool> out(b.size());
  for (size_t k = 0; k < b.size(); ++k) out[k] = b[k].i0 >= 0;
  return out;
}

// `span` cut at its unmeasured frames into the runs of measured ones: each run is exported as an
// episode of its own, so that no sequence jumps across a silence of the robot.
std::vector<Span> measured_runs(Span span, const std::vector<bool>& measured) {
  std::vector<Span> runs;
  for (int64_t k = span.first; k < span.first + span.count;) {
    if (!measured[k]) {
      ++k;
      continue;
    }
    const int64_t first = k;
    while (k < span.first + span.count && measured[k]) ++k;
    runs.push_back({first, k - first});
  }
  return runs;
}

// Rows `span` of a row-major matrix `width` wide.
template <typename T>
std::vector<T> rows(const std::vector<T>& v, Span span, size_t width) {
  return std::vector<T>(v.begin() + static_cast<long>(span.first * width),
                        v.begin() + static_cast<long>((span.first + span.count) * width));
}

// Points of the span's frames, `points` per frame, written frame by frame into a [M, points, 3]
// dataset.
void write_points(hid_t parent, const std::string& name, const dataset::EpisodeReader& r,
                  int points, Span span) {
  const hsize_t m = static_cast<hsize_t>(span.count), p = static_cast<hsize_t>(points);
  const hsize_t dims[3] = {m, p, 3};
  H5 space(H5Screate_simple(3, dims, nullptr), "dataspace");
  H5 dcpl(H5Pcreate(H5P_DATASET_CREATE), "dcpl");
  if (m > 0) {
    const hsize_t chunk[3] = {1, p, 3};
    H5Pset_chunk(dcpl, 3, chunk);
  }
  H5 lcpl(H5Pcreate(H5P_LINK_CREATE), "link plist");
  H5Pset_create_intermediate_group(lcpl, 1);
  H5 d(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_FLOAT, space, lcpl, dcpl, H5P_DEFAULT),
       "create " + name);
  std::vector<float> xyz(static_cast<size_t>(r.attributes().points_per_frame) * 3);
  const hsize_t one[3] = {1, p, 3};
  H5 mem(H5Screate_simple(3, one, nullptr), "memory space");
  for (hsize_t k = 0; k < m; ++k) {
    const int64_t frame = span.first + static_cast<int64_t>(k);
    if (r.fast_point_chunks())
      dataset::decode_point_chunk(r.read_point_chunk(frame), xyz);
    else
      r.read_points(frame, xyz);
    const hsize_t start[3] = {k, 0, 0};
    H5 file_space(H5Dget_space(d), "file space");
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, one, nullptr);
    h5_check(H5Dwrite(d, H5T_NATIVE_FLOAT, mem, file_space, H5P_DEFAULT, xyz.data()),
             "write " + name);
  }
}

std::vector<double> doubles(const dataset::EpisodeReader& r, const char* path) {
  return r.num_frames() ? r.read_doubles(path, 0, r.num_frames()) : std::vector<double>{};
}

// One episode's frame-aligned qpos and the state and action rows the export writes from it.
struct LowDim {
  std::vector<double> qpos, state, action;
};
LowDim low_dim(const dataset::EpisodeReader& r, const std::vector<Part>& state_parts,
               const std::vector<Part>& action_parts, const std::vector<Span>& exported) {
  LowDim d;
  d.qpos = doubles(r, dataset::path::kQpos);
  const auto a = doubles(r, dataset::path::kAction), l = doubles(r, dataset::path::kLocoCommand);
  d.state = assemble(state_parts, d.qpos, a, l, r.num_frames());
  d.action = assemble(action_parts, d.qpos, a, l, r.num_frames());
  // A trainer must never see a NaN: the loco height is NaN where none was ever commanded.
  for (const auto* v : {&d.state, &d.action}) {
    const size_t width = v->size() / static_cast<size_t>(std::max<int64_t>(1, r.num_frames()));
    for (const Span& span : exported) {
      for (size_t i = static_cast<size_t>(span.first) * width;
           i < static_cast<size_t>(span.first + span.count) * width; ++i)
        if (!std::isfinite((*v)[i])) {
          throw std::runtime_error(
              r.path().string() + ": the " + (v == &d.state ? "state" : "action") + " of frame " +
              std::to_string(i / width) + " has a non-finite value in column " +
              std::to_string(i % width) +
              (std::isnan((*v)[i]) ? " (NaN: never heard or commanded — a Dex3 hand that sent no "
                                     "state, or a loco height never set; choose parts without it, "
                                     "e.g. arms, loco_velocity)"
                                   : ""));
        }
    }
  }
  return d;
}

}  // namespace

void ExportOptions::validate() const {
  if (points < 1 || points > 4096) throw std::invalid_argument("--points must be 1..4096");
  if (jobs < 0) throw std::invalid_argument("--jobs must be >= 0");
  if (compressor != "zstd" && compressor != "lz4" && compressor != "blosclz")
    throw std::invalid_argument("--compressor must be zstd, lz4 or blosclz");
  if (clevel < 1 || clevel > 9) throw std::invalid_argument("--clevel must be 1..9");
  if (min_weight && !(*min_weight >= 0 && *min_weight <= 1))
    throw std::invalid_argument("--min-weight must be within 0..1");
  parse_spec(state, false);
  parse_spec(action, true);
}

int spec_width(const std::string& spec, bool action) {
  int w = 0;
  for (const Part& p : parse_spec(spec, action)) w += p.count;
  return w;
}

std::vector<std::filesystem::path> list_episodes(const std::vector<std::filesystem::path>& inputs,
                                                 const ExportOptions& o) {
  std::vector<std::filesystem::path> files;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (std::filesystem::is_directory(in, ec)) {
      std::vector<std::filesystem::path> here;
      for (const auto& e : std::filesystem::directory_iterator(in, ec)) {
        const std::string name = e.path().filename().string();
        if (!dataset::is_partial_file_name(name) && dataset::parse_episode_index(name))
          here.push_back(e.path());
      }
      // Said, not skipped: a forgotten output path among the inputs is the usual cause.
      if (here.empty())
        throw std::runtime_error(in.string() + ": a directory without episode_NNNNNN.h5 files");
      std::sort(here.begin(), here.end());
      files.insert(files.end(), here.begin(), here.end());
    } else if (std::filesystem::exists(in, ec)) {
      files.push_back(in);
    } else {
      throw std::runtime_error(in.string() + ": no such file or directory");
    }
  }
  if (!o.episode_indices.empty()) {
    const std::set<int> want(o.episode_indices.begin(), o.episode_indices.end());
    std::erase_if(files, [&](const std::filesystem::path& p) {
      const auto i = dataset::parse_episode_index(p.filename().string());
      return !i || !want.count(*i);
    });
  }
  return files;
}

ExportResult export_episodes(ExportFormat format, const std::vector<std::filesystem::path>& inputs,
                             const std::filesystem::path& output, const ExportOptions& o) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const auto state_parts = parse_spec(o.state, false), action_parts = parse_spec(o.action, true);
  ExportResult res;
  res.output = output;
  res.state_dim = spec_width(o.state, false);
  res.action_dim = spec_width(o.action, true);
  const auto files = list_episodes(inputs, o);
  if (files.empty()) throw std::runtime_error("no episodes to export (episode_NNNNNN.h5 files)");
  const auto out_path = PartialOutput::normalized(output);
  for (const auto& in : inputs) {
    const auto n = PartialOutput::normalized(in);
    const auto rel = n.lexically_relative(out_path);
    if (n == out_path || (!rel.empty() && *rel.begin() != ".."))
      throw std::runtime_error(output.string() +
                               ": the output would replace or contain the input " + in.string() +
                               " (was the output argument forgotten?)");
  }

  // Check every episode first (one open at a time): a bad one fails the export before
  // anything is written.
  struct Item {
    std::filesystem::path path;
    std::vector<Span> runs;  // each exported as an episode
  };
  std::vector<Item> readers;
  int64_t total_frames = 0;
  for (const auto& f : files) {
    try {
      dataset::EpisodeReader r(f);
      if (o.success_only && r.attributes().success != 1) continue;
      if (r.attributes().points_per_frame < o.points)
        throw dataset::FormatError(
            f.filename().string() + ": has " + std::to_string(r.attributes().points_per_frame) +
            " points per frame, fewer than --points " + std::to_string(o.points));
      Span span{0, r.num_frames()};
      if (o.min_weight) {
        if (!r.has_dataset(dataset::path::kActionWeight))
          throw dataset::FormatError(f.filename().string() +
                                     ": has no /action_weight (recorded before the weight was "
                                     "kept): export it without --min-weight");
        const auto w = r.read_doubles(dataset::path::kActionWeight, 0, r.num_frames());
        auto full = [&](int64_t k) {
          return w[k] >= *o.min_weight;
        };  // NaN (nothing sent yet): not
        int64_t first = 0, last = r.num_frames();
        while (first < last && !full(first)) ++first;
        while (last > first && !full(last - 1)) --last;
        span = {first, last - first};
        res.frames_trimmed += r.num_frames() - span.count;
        for (int64_t k = first; k < last; ++k) res.frames_below_weight += !full(k);
        if (span.count == 0) {
          res.skipped.push_back(f.filename().string() +
                                ": every frame was sent below --min-weight");
          continue;
        }
      }
      const auto measured = measured_frames(r);
      auto runs = measured_runs(span, measured);
      int64_t kept = 0;
      for (const Span& s : runs) kept += s.count;
      if (kept < span.count) {
        res.frames_unmeasured += span.count - kept;
        res.split.push_back(
            f.filename().string() + ": " + std::to_string(span.count - kept) + " of " +
            std::to_string(span.count) +
            " frames lie in a joint-state silence over 100 ms (no qpos), left out; " +
            (runs.size() == 1 ? std::string("1 sequence")
                              : std::to_string(runs.size()) + " sequences") +
            " exported");
      }
      if (runs.empty()) {
        res.skipped.push_back(f.filename().string() +
                              ": no frame has a measured joint state (qpos NaN throughout)");
        continue;
      }
      total_frames += kept;
      std::error_code ec;
      res.bytes_read += std::filesystem::file_size(f, ec);
      readers.push_back({f, std::move(runs)});
    } catch (const std::exception& e) {
      if (!o.skip_invalid)
        throw std::runtime_error(std::string(e.what()) + " (use --skip-invalid to leave it out)");
      res.skipped.push_back(e.what());
    }
  }
  if (readers.empty())
    throw std::runtime_error("no episode left to export (--success-only and the labels?)");
  const int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  PartialOutput out(output, o.force);
  int total_runs = 0;
  for (const auto& item : readers) total_runs += static_cast<int>(item.runs.size());
  ExportProgress prog{0, total_runs, 0, total_frames};
  const int P = o.points;

  if (format == ExportFormat::kDp3Zarr) {
    const auto root = out.path();
    write_zarr_group(root);
    write_zarr_group(root / "data");
    write_zarr_group(root / "meta");
    auto opts = [&](ZarrDtype t, std::vector<uint64_t> row) {
      ZarrArrayOptions z;
      z.dtype = t;
      z.row_shape = std::move(row);
      z.cname = o.compressor;
      z.clevel = o.clevel;
      return z;
    };
    ZarrArrayWriter pc(root / "data" / "point_cloud",
                       opts(ZarrDtype::kFloat32, {static_cast<uint64_t>(P), 3}));
    ZarrArrayWriter state(root / "data" / "state",
                          opts(ZarrDtype::kFloat32, {static_cast<uint64_t>(res.state_dim)}));
    ZarrArrayWriter action(root / "data" / "action",
                           opts(ZarrDtype::kFloat32, {static_cast<uint64_t>(res.action_dim)}));
    ZarrArrayWriter ends(root / "meta" / "episode_ends", opts(ZarrDtype::kInt64, {}));
    const uint64_t chunk = pc.chunk_rows();
    Workers workers(jobs);
    // One task per zarr chunk of the point cloud: decode, keep P points, compress, write.
    struct Batch {
      std::vector<dataset::StoredPointChunk> stored;
      std::vector<float> decoded;  // frames read through HDF5 (scale-offset files)
      std::vector<bool> is_stored;
      std::vector<size_t> offset;
    };
    auto batch = std::make_shared<Batch>();
    uint64_t chunk_index = 0, frames_in_batch = 0;
    const int ppf_max = 4096;
    auto flush = [&]() {
      if (frames_in_batch == 0) return;
      const uint64_t index = chunk_index++, rows = frames_in_batch;
      workers.submit([&pc, b = std::move(batch), index, rows, P] {
        std::vector<float> chunk_data(rows * P * 3);
        thread_local std::vector<float> frame;
        size_t stored_i = 0;
        for (uint64_t f = 0; f < rows; ++f) {
          const float* src;
          if (b->is_stored[f]) {
            frame.resize(static_cast<size_t>(ppf_max) * 3);
            dataset::decode_point_chunk(b->stored[stored_i++], frame);
            src = frame.data();
          } else {
            src = &b->decoded[b->offset[f]];
          }
          std::copy_n(src, static_cast<size_t>(P) * 3, &chunk_data[f * P * 3]);
        }
        pc.write_chunk(index, chunk_data.data(), rows);
      });
      batch = std::make_shared<Batch>();
      frames_in_batch = 0;
    };
    int64_t end = 0;
    std::vector<float> xyz;
    for (const auto& item : readers) {
      const dataset::EpisodeReader r(item.path);
      const bool fast = r.fast_point_chunks() && r.attributes().points_per_frame == ppf_max;
      xyz.resize(static_cast<size_t>(r.attributes().points_per_frame) * 3);
      const LowDim all = low_dim(r, state_parts, action_parts, item.runs);
      for (const Span& span : item.runs) {
        const int64_t m = span.count;
        for (int64_t k = span.first; k < span.first + m; ++k) {
          if (fast) {
            batch->stored.push_back(r.read_point_chunk(k));
            batch->is_stored.push_back(true);
            batch->offset.push_back(0);
          } else {
            r.read_points(k, xyz);
            batch->offset.push_back(batch->decoded.size());
            batch->decoded.insert(batch->decoded.end(), xyz.begin(),
                                  xyz.begin() + static_cast<long>(P) * 3);
            batch->is_stored.push_back(false);
          }
          if (++frames_in_batch == chunk) flush();
        }
        const auto st = rows(all.state, span, res.state_dim),
                   ac = rows(all.action, span, res.action_dim);
        const std::vector<float> s32(st.begin(), st.end()), a32(ac.begin(), ac.end());
        state.append(s32.data(), static_cast<uint64_t>(m));
        action.append(a32.data(), static_cast<uint64_t>(m));
        end += m;
        ends.append(&end, 1);
        res.frames += m;
        ++res.episodes;
        prog.episode = res.episodes;
        prog.frames = res.frames;
        if (o.progress) o.progress(prog);
      }
    }
    flush();
    workers.wait();
    pc.finish(res.frames);
    state.finish();
    action.finish();
    ends.finish();
    res.bytes_written =
        pc.bytes_written() + state.bytes_written() + action.bytes_written() + ends.bytes_written();
  } else if (format == ExportFormat::kActHdf5) {
    std::filesystem::create_directories(out.path());
    int n = 0;
    for (const auto& item : readers) {
      const dataset::EpisodeReader r(item.path);
      const LowDim all = low_dim(r, state_parts, action_parts, item.runs);
      const auto qvel_all = qvel_at_frames(r);
      for (const Span& span : item.runs) {
        const auto path = out.path() / ("episode_" + std::to_string(n++) + ".hdf5");
        H5 file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                "create " + path.string());
        const hsize_t m = static_cast<hsize_t>(span.count);
        const auto state = rows(all.state, span, res.state_dim),
                   action = rows(all.action, span, res.action_dim);
        const auto qvel = rows(qvel_all, span, 43);
        write_matrix(file, "/observations/qpos", H5T_NATIVE_DOUBLE, state.data(),
                     {m, static_cast<hsize_t>(res.state_dim)});
        if (o.state == "qpos")
          write_matrix(file, "/observations/qvel", H5T_NATIVE_DOUBLE, qvel.data(), {m, 43});
        write_points(file, "/observations/point_cloud", r, P, span);
        write_matrix(file, "/action", H5T_NATIVE_DOUBLE, action.data(),
                     {m, static_cast<hsize_t>(res.action_dim)});
        write_bool_attr(file, "sim", r.attributes().sim);
        write_string_attr(file, "source_episode", r.path().filename().string());
        write_attr<int64_t>(file, "source_first_frame", H5T_NATIVE_INT64, span.first);
        H5Fflush(file, H5F_SCOPE_GLOBAL);
        res.frames += span.count;
        ++res.episodes;
        std::error_code ec;
        res.bytes_written += std::filesystem::file_size(path, ec);
        prog.episode = res.episodes;
        prog.frames = res.frames;
        if (o.progress) o.progress(prog);
      }
    }
  } else {
    {
      H5 file(H5Fcreate(out.path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
              "create " + out.path().string());
      H5 data = group(file, "data");
      int n = 0;
      for (const auto& item : readers) {
        const dataset::EpisodeReader r(item.path);
        const LowDim all = low_dim(r, state_parts, action_parts, item.runs);
        const auto qvel_all = qvel_at_frames(r);
        for (const Span& span : item.runs) {
          const std::string demo = "demo_" + std::to_string(n++);
          H5 g = group(data, demo);
          const hsize_t m = static_cast<hsize_t>(span.count);
          const auto state = rows(all.state, span, res.state_dim),
                     action = rows(all.action, span, res.action_dim);
          const auto qpos = rows(all.qpos, span, 43), qvel = rows(qvel_all, span, 43);
          write_matrix(g, "obs/state", H5T_NATIVE_DOUBLE, state.data(),
                       {m, static_cast<hsize_t>(res.state_dim)});
          write_matrix(g, "obs/qpos", H5T_NATIVE_DOUBLE, qpos.data(), {m, 43});
          write_matrix(g, "obs/qvel", H5T_NATIVE_DOUBLE, qvel.data(), {m, 43});
          write_points(g, "obs/point_cloud", r, P, span);
          write_matrix(g, "actions", H5T_NATIVE_DOUBLE, action.data(),
                       {m, static_cast<hsize_t>(res.action_dim)});
          std::vector<double> rewards(m, 0.0);
          std::vector<int64_t> dones(m, 0);
          if (m > 0) {
            dones.back() = 1;
            // Only the sequence that ends the episode ends in its success.
            const bool last = &span == &item.runs.back();
            rewards.back() = last && r.attributes().success == 1 ? 1.0 : 0.0;
          }
          write_matrix(g, "rewards", H5T_NATIVE_DOUBLE, rewards.data(), {m});
          write_matrix(g, "dones", H5T_NATIVE_INT64, dones.data(), {m});
          write_attr<int64_t>(g, "num_samples", H5T_NATIVE_INT64, static_cast<int64_t>(m));
          write_string_attr(g, "source_episode", r.path().filename().string());
          write_attr<int64_t>(g, "source_first_frame", H5T_NATIVE_INT64, span.first);
          res.frames += span.count;
          ++res.episodes;
          prog.episode = res.episodes;
          prog.frames = res.frames;
          if (o.progress) o.progress(prog);
        }
      }
      write_attr<int64_t>(data, "total", H5T_NATIVE_INT64, res.frames);
      const nlohmann::json env = {{"env_name", "omnidp_unitree_g1_mid360"},
                                  {"type", 2},
                                  {"env_kwargs",
                                   {{"robot", "unitree_g1_29dof_dex3"},
                                    {"lidar", "livox_mid360"},
                                    {"state", o.state},
                                    {"action", o.action},
                                    {"points", P},
                                    {"frame_hz", 10}}}};
      write_string_attr(data, "env_args", env.dump());
    }
    std::error_code ec;
    res.bytes_written = std::filesystem::file_size(out.path(), ec);
  }
  out.commit();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace omnidp::converters
