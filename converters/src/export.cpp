#include "omnidp/converters/export.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "export_sink.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/frame_alignment.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::converters {

namespace {

// Frame-aligned rows of one episode, assembled from a selection's parts.
template <typename Selection>
std::vector<double> assemble(const Selection& parts, const std::vector<double>& qpos,
                             const std::vector<double>& action, const std::vector<double>& loco,
                             int64_t frames) {
  const int w = width(parts);
  std::vector<double> out(static_cast<size_t>(frames) * w);
  for (int64_t k = 0; k < frames; ++k) {
    double* row = &out[k * w];
    for (const auto part : parts) {
      const Columns c = columns(part);
      if (c.source == Source::kLocoHeight) {  // (height, 1), or (0, 0) where none was commanded
        const double h = loco[k * g1::kLocoDim + 3];
        row[0] = std::isnan(h) ? 0.0 : h;
        row[1] = std::isnan(h) ? 0.0 : 1.0;
        row += c.count;
        continue;
      }
      const double* src = c.source == Source::kQpos     ? &qpos[k * g1::kNumJoints]
                          : c.source == Source::kAction ? &action[k * g1::kNumUpperBody]
                                                        : &loco[k * g1::kLocoDim];
      std::copy_n(src + c.first, c.count, row);
      row += c.count;
    }
  }
  return out;
}

// Velocities at frame time: raw dq interpolated like qpos (NaN where qpos is: never exported).
std::vector<double> qvel_at_frames(const dataset::EpisodeReader& r) {
  const auto& ft = r.frame_times();
  const auto pt = r.stream_times(dataset::Stream::kProprio);
  constexpr int J = g1::kNumJoints;
  std::vector<double> out(ft.size() * J, std::numeric_limits<double>::quiet_NaN());
  if (pt.empty()) return out;
  const auto brackets = dataset::interpolation_brackets(pt, ft, dataset::kMaxQposGapNs);
  constexpr int64_t kBlockRows = 4096;  // dq rows read at a time
  dataset::RowBlocks dq(r, dataset::path::kProprioDq, static_cast<int64_t>(pt.size()), kBlockRows);
  for (size_t k = 0; k < ft.size(); ++k) {
    const auto& b = brackets[k];
    if (b.i0 < 0) continue;
    std::array<double, J> d0;
    std::copy_n(dq.row(b.i0), J, d0.begin());  // before row(i1) may load the next block
    const double* d1 = dq.row(b.i1);
    for (int j = 0; j < J; ++j) out[k * J + j] = (1 - b.w) * d0[j] + b.w * d1[j];
  }
  return out;
}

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

std::vector<double> doubles(const dataset::EpisodeReader& r, const char* path) {
  return r.num_frames() ? r.read_doubles(path, 0, r.num_frames()) : std::vector<double>{};
}

// One episode's frame-aligned qpos and the state and action rows the export writes from it.
struct LowDim {
  std::vector<double> qpos, state, action;
};
LowDim low_dim(const dataset::EpisodeReader& r, const StateSelection& state_parts,
               const ActionSelection& action_parts, const std::vector<Span>& exported) {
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
              (std::isnan((*v)[i])
                   ? " (NaN: never heard or commanded — a Dex3 hand that sent no "
                     "state, or a loco height never set; choose parts without it, "
                     "e.g. arms, loco_velocity, or loco_height for the height with its flag)"
                   : ""));
        }
    }
  }
  return d;
}

// The velocity of each state column: dq for joint columns, NaN for the loco command's.
std::vector<double> state_velocity(const StateSelection& parts, const std::vector<double>& qvel,
                                   int64_t frames) {
  const std::vector<double> none_a(static_cast<size_t>(frames) * g1::kNumUpperBody,
                                   std::numeric_limits<double>::quiet_NaN()),
      none_l(static_cast<size_t>(frames) * g1::kLocoDim, std::numeric_limits<double>::quiet_NaN());
  auto out = assemble(parts, qvel, none_a, none_l, frames);
  // loco_height's (0, 0) means "none commanded", not a speed: NaN like the other loco columns.
  const int w = width(parts);
  int first = 0;
  for (const auto part : parts) {
    const Columns c = columns(part);
    if (c.source == Source::kLocoHeight)
      for (int64_t k = 0; k < frames; ++k)
        std::fill_n(&out[static_cast<size_t>(k * w + first)], c.count,
                    std::numeric_limits<double>::quiet_NaN());
    first += c.count;
  }
  return out;
}

// The first `points` points of each frame of `span`, drawn as images (cloud_image.hpp).
std::vector<uint8_t> render_images(const dataset::EpisodeReader& r, Span span, int points,
                                   CloudImageKind kind, int size_px) {
  const CloudImageOptions io{kind, size_px,
                             r.attributes().crop_radius_m > 0 ? r.attributes().crop_radius_m
                                                              : dataset::kDefaultCropRadiusM};
  const size_t image_bytes = static_cast<size_t>(size_px) * size_px * 3;
  std::vector<uint8_t> out(static_cast<size_t>(span.count) * image_bytes);
  std::vector<float> xyz(static_cast<size_t>(r.attributes().points_per_frame) * 3);
  for (int64_t k = 0; k < span.count; ++k) {
    detail::read_frame_points(r, span.first + k, xyz);
    render_cloud_image(std::span<const float>(xyz.data(), static_cast<size_t>(points) * 3), io,
                       std::span<uint8_t>(&out[static_cast<size_t>(k) * image_bytes], image_bytes));
  }
  return out;
}

// The upper median of a non-empty vector.
template <typename T>
T median(std::vector<T> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Median spacing of an episode's frames [s]; NaN with fewer than two frames.
double frame_period_s(const dataset::EpisodeReader& r) {
  const auto& t = r.frame_times();
  if (t.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  std::vector<int64_t> d(t.size() - 1);
  for (size_t i = 1; i < t.size(); ++i) d[i - 1] = t[i] - t[i - 1];
  const double period = median(std::move(d)) * 1e-9;
  return period > 0 ? period : std::numeric_limits<double>::quiet_NaN();  // a broken time axis
}

bool has_clouds(const dataset::EpisodeAttributes& a) {
  return a.missing.find("point_cloud") == std::string::npos;
}

}  // namespace

void ExportOptions::validate() const {
  if (points < 1 || points > dataset::kDefaultPointsPerFrame)
    throw std::invalid_argument("--points must be 1.." +
                                std::to_string(dataset::kDefaultPointsPerFrame));
  if (jobs < 0) throw std::invalid_argument("--jobs must be >= 0");
  if (compressor != "zstd" && compressor != "lz4" && compressor != "blosclz")
    throw std::invalid_argument("--compressor must be zstd, lz4 or blosclz");
  if (clevel < 1 || clevel > 9) throw std::invalid_argument("--clevel must be 1..9");
  if (min_weight && !(*min_weight >= 0 && *min_weight <= 1))
    throw std::invalid_argument("--min-weight must be within 0..1");
  if (image != CloudImageKind::kNone) CloudImageOptions{image, image_size, 1.0}.validate();
  if (pad_to && *pad_to < 1) throw std::invalid_argument("--pad-to must be >= 1 frame");
  if (!(val_fraction >= 0 && val_fraction < 1))
    throw std::invalid_argument("--val-fraction must be within [0, 1)");
  if (state.empty()) throw std::invalid_argument("--state is empty");
  if (action.empty()) throw std::invalid_argument("--action is empty");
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
  ExportResult res;
  res.output = output;
  res.state_dim = width(o.state);
  res.action_dim = width(o.action);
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
    bool clouds = true;      // has measured point clouds (not an import without them)
    double period_s = 0;     // median frame spacing
    std::string no_copy;     // why its point chunks cannot be copied as stored; empty: they can
    std::optional<dataset::EpisodeReader> open;  // kept from the check (small exports)
  };
  // Files kept open from the check to the export (each open file holds HDF5's caches).
  constexpr size_t kKeepOpen = 64;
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
      // A state or action value that is not finite fails here, before anything is written (and
      // --skip-invalid leaves the episode out), not in the middle of the export.
      (void)low_dim(r, o.state, o.action, runs);
      total_frames += kept;
      std::error_code ec;
      res.bytes_read += std::filesystem::file_size(f, ec);
      std::string no_copy;
      if (!r.fast_point_chunks())
        no_copy = r.attributes().lidar_precision == "mm"
                      ? "scale-offset (--lidar-precision mm) clouds"
                      : "its point cloud is not float32 shuffle + zstd, one frame per chunk";
      else if (r.attributes().points_per_frame != o.points)
        no_copy = "--points " + std::to_string(o.points) + " of its " +
                  std::to_string(r.attributes().points_per_frame) + " points per frame";
      readers.push_back(
          {f, std::move(runs), has_clouds(r.attributes()), frame_period_s(r), no_copy, {}});
      if (readers.size() <= kKeepOpen) readers.back().open.emplace(std::move(r));
    } catch (const std::exception& e) {
      if (!o.skip_invalid)
        throw std::runtime_error(std::string(e.what()) + " (use --skip-invalid to leave it out)");
      res.skipped.push_back(e.what());
    }
  }
  if (readers.empty())
    throw std::runtime_error("no episode left to export (--success-only and the labels?)");
  if (o.pad_to && format != ExportFormat::kActHdf5)
    throw std::invalid_argument("--pad-to is for --to act-hdf5 (ACT stacks whole episodes)");
  if (o.normalize_actions && format != ExportFormat::kRobomimic)
    throw std::invalid_argument("--normalize-actions is for --to robomimic");
  // Episodes that do not belong together: imports without clouds beside LiDAR episodes, or
  // other frame rates (xr_teleoperate's 60 Hz beside the MID-360's 10 Hz).
  {
    const Item* with = nullptr;
    const Item* without = nullptr;
    const Item *fastest = nullptr, *slowest = nullptr;
    for (const auto& it : readers) {
      (it.clouds ? with : without) = &it;
      if (!std::isfinite(it.period_s)) continue;
      if (!fastest || it.period_s < fastest->period_s) fastest = &it;
      if (!slowest || it.period_s > slowest->period_s) slowest = &it;
    }
    std::string problem;
    if (with && without)
      problem = without->path.filename().string() +
                " has no point clouds (imported; its clouds are zeros) but " +
                with->path.filename().string() + " has";
    else if (fastest && slowest && slowest->period_s > 1.1 * fastest->period_s)
      problem = fastest->path.filename().string() + " has frames at " +
                std::to_string(std::lround(1 / fastest->period_s)) + " Hz but " +
                slowest->path.filename().string() + " at " +
                std::to_string(std::lround(1 / slowest->period_s)) + " Hz";
    if (!problem.empty() && !o.allow_mixed)
      throw std::runtime_error(problem +
                               ": a policy trained on both would learn the difference; export "
                               "them apart, or add --allow-mixed");
    if (!problem.empty()) res.warnings.push_back(problem + " (--allow-mixed)");
    if (without && !with)
      res.warnings.push_back(
          "no episode has point clouds (imported: they are zeros): train on the joints only");
  }
  // Point-cloud chunks copied as stored when every episode allows it.
  const Item* blocker = nullptr;
  for (const auto& it : readers)
    if (!it.no_copy.empty() && !blocker) blocker = &it;
  if (o.point_chunks == PointChunks::kCopy && blocker)
    throw std::runtime_error(blocker->path.filename().string() +
                             ": point chunks cannot be copied as stored (" + blocker->no_copy +
                             "); use --point-chunks recode");
  const bool copy_chunks = o.point_chunks != PointChunks::kRecode && !blocker;
  const std::string recoded =
      format == ExportFormat::kDp3Zarr
          ? "decoded and recompressed (Blosc " + o.compressor + " " + std::to_string(o.clevel) + ")"
          : "decoded, stored uncompressed";
  res.point_chunks =
      copy_chunks ? "copied as stored (shuffle + zstd, one frame per chunk)"
      : o.point_chunks == PointChunks::kRecode
          ? recoded + " (--point-chunks recode)"
          : recoded + ": " + blocker->path.filename().string() + " has " + blocker->no_copy;
  const int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  PartialOutput out(output, o.force);
  int total_runs = 0;
  for (const auto& item : readers) total_runs += static_cast<int>(item.runs.size());
  ExportProgress prog{0, total_runs, 0, total_frames};
  // The frame rate the exported episodes were recorded at (their median spacing).
  std::vector<double> periods;
  for (const auto& it : readers)
    if (std::isfinite(it.period_s)) periods.push_back(it.period_s);
  const double frame_hz =
      periods.empty() ? std::numeric_limits<double>::quiet_NaN() : 1 / median(std::move(periods));
  const detail::ExportLayout layout{o.points, res.state_dim, res.action_dim, o.state, o.action,
                                    o.image,  o.image_size,  copy_chunks,    frame_hz};
  std::unique_ptr<detail::ExportSink> sink;
  switch (format) {
    case ExportFormat::kDp3Zarr:
      sink = detail::make_dp3_zarr_sink(out.path(), layout, o, jobs);
      break;
    case ExportFormat::kActHdf5:
      sink = detail::make_act_hdf5_sink(out.path(), layout, o);
      break;
    case ExportFormat::kRobomimic:
      sink = detail::make_robomimic_sink(out.path(), layout, o);
      break;
  }
  for (auto& item : readers) {
    if (!item.open) item.open.emplace(item.path);
    const dataset::EpisodeReader& r = *item.open;
    const LowDim all = low_dim(r, o.state, o.action, item.runs);
    const auto qvel_all = sink->wants_qvel() ? qvel_at_frames(r) : std::vector<double>{};
    const auto state_vel_all = sink->wants_qvel()
                                   ? state_velocity(o.state, qvel_all, r.num_frames())
                                   : std::vector<double>{};
    for (const Span& span : item.runs) {
      const auto state = rows(all.state, span, res.state_dim),
                 action = rows(all.action, span, res.action_dim),
                 qpos = rows(all.qpos, span, g1::kNumJoints);
      const auto qvel =
          sink->wants_qvel() ? rows(qvel_all, span, g1::kNumJoints) : std::vector<double>{};
      const auto state_vel =
          sink->wants_qvel() ? rows(state_vel_all, span, res.state_dim) : std::vector<double>{};
      const auto images = o.image != CloudImageKind::kNone
                              ? render_images(r, span, o.points, o.image, o.image_size)
                              : std::vector<uint8_t>{};
      sink->write({r, span.first, span.count, state, action, qpos, qvel, state_vel, images,
                   &span == &item.runs.back()});
      res.frames += span.count;
      ++res.episodes;
      prog.episode = res.episodes;
      prog.frames = res.frames;
      if (o.progress) o.progress(prog);
    }
    item.open.reset();
  }
  res.bytes_written = sink->finish();
  sink->report(res);
  sink.reset();
  out.commit();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace omnidp::converters
