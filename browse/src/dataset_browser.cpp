#include "omnidp/browse/dataset_browser.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/view/view_messages.hpp"

namespace omnidp::browse {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
double ratio(uint64_t stored, uint64_t logical) {
  return logical ? static_cast<double>(stored) / static_cast<double>(logical) : 0.0;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// "1234" [ms] of `s` seconds (no integer conversion of a value that may be absurd).
std::string ms_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", s * 1e3);
  return b;
}

// later − earlier [s], exact to the ns; saturated (a damaged file's times may lie anywhere).
double seconds(int64_t later, int64_t earlier) {
  int64_t d;
  if (__builtin_sub_overflow(later, earlier, &d)) d = later > earlier ? INT64_MAX : INT64_MIN;
  return static_cast<double>(d) * 1e-9;
}
}  // namespace

namespace {
// The attributes the pages show (summary_json adds the format's own).
json attributes_json(const dataset::EpisodeAttributes& a) {
  return {{"status", a.status},
          {"success", a.success},
          {"sim", a.sim ? 1 : 0},
          {"task", a.task},
          {"operator", a.operator_name},
          {"notes", a.notes},
          {"start_time_ns", a.start_time_ns},
          {"end_time_ns", a.end_time_ns},
          {"lidar_model", a.lidar_model},
          {"crop_radius_m", a.crop_radius_m},
          {"points_per_frame", a.points_per_frame},
          {"created_by", a.created_by},
          {"lidar_precision", a.lidar_precision}};
}
}  // namespace

json summary_json(const dataset::EpisodeSummary& s) {
  const auto& a = s.attributes;
  json j;
  j["file"] = s.file;
  j["attributes"] = attributes_json(a);
  j["attributes"]["format"] = a.format;
  j["attributes"]["format_version"] = a.format_version;
  j["attributes"]["robot"] = a.robot;
  j["attributes"]["episode_index"] = a.episode_index;
  // The Livox input's counters as the recorder stored them; null when not measured.
  j["lidar_input"] = nullptr;
  if (!a.lidar_input.empty()) {
    try {
      j["lidar_input"] = json::parse(a.lidar_input);
    } catch (const json::exception&) {
      j["lidar_input"] = a.lidar_input;  // shown as stored
    }
  }
  j["num_frames"] = s.num_frames;
  j["duration_s"] = s.duration_s;
  for (const auto& st : s.streams)
    j["streams"][st.name] = {{"count", st.count},
                             {"duration_s", st.duration_s},
                             {"rate_hz", st.rate_hz},
                             {"max_gap_s", st.max_gap_s},
                             {"gaps", st.gaps}};
  j["joints"] = json::array();
  for (const auto& jr : s.joints)
    j["joints"].push_back(
        {{"name", jr.name}, {"min", number_or_null(jr.min)}, {"max", number_or_null(jr.max)}});
  j["file_bytes"] = s.file_bytes;
  j["logical_bytes"] = s.logical_bytes;
  j["stored_bytes"] = s.stored_bytes;
  j["compression_ratio"] = ratio(s.stored_bytes, s.logical_bytes);
  j["point_cloud_compression_ratio"] =
      ratio(s.point_cloud_stored_bytes, s.point_cloud_logical_bytes);
  return j;
}

std::vector<fs::path> episode_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (dataset::parse_episode_index(name) || name.ends_with(".h5")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

// One file as last opened: a changed file (size or time) is opened anew.
struct Entry {
  int64_t mtime_ns = 0;
  uintmax_t size = 0;
  std::unique_ptr<dataset::EpisodeReader> reader;
  std::string error;  // opening failed: why
  std::optional<json> summary;
  std::optional<validation::EpisodeReport> report;
};

json finding_json(const validation::Finding& f) {
  return {{"rule", f.rule},
          {"severity", validation::to_string(f.severity)},
          {"where", f.where},
          {"row", f.row},
          {"message", f.message}};
}

// Row `k` of `stride`-thinned rows of an n×cols series, as arrays.
json thinned(const std::vector<double>& v, int64_t rows, size_t cols, int64_t stride) {
  json out = json::array();
  for (int64_t i = 0; i < rows; i += stride) {
    json row = json::array();
    for (size_t c = 0; c < cols; ++c) row.push_back(number_or_null(v[i * cols + c]));
    out.push_back(std::move(row));
  }
  return out;
}

// Spans of consecutive frames where `bad(i)` holds, as events.
template <typename Pred>
void spans(const std::vector<int64_t>& t, int64_t t0, Pred bad, const char* kind,
           const std::string& text, json& events) {
  for (size_t i = 0; i < t.size();) {
    if (!bad(i)) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j + 1 < t.size() && bad(j + 1)) ++j;
    events.push_back({{"kind", kind},
                      {"t_s", seconds(t[i], t0)},
                      {"duration_s", seconds(t[j], t[i])},
                      {"frames", j - i + 1},
                      {"text", text}});
    i = j + 1;
  }
}

}  // namespace

struct DatasetBrowser::Impl {
  fs::path root;
  bool is_dir = false;
  BrowserOptions options;
  std::mutex mutex;  // all HDF5 access and the cache
  std::map<std::string, Entry> cache;
  view::RobotViewModel robot = view::RobotViewModel::make(robot::RobotModel::g1());
  robot::KinematicsData fk;

  std::vector<fs::path> files() const { return is_dir ? episode_files(root) : std::vector{root}; }

  // The file called `name` among the browsed ones (never a path of the client's).
  std::optional<fs::path> find(const std::string& name) const {
    for (const auto& f : files())
      if (f.filename().string() == name) return f;
    return std::nullopt;
  }

  // mutex held.
  Entry& open(const fs::path& file) {
    struct stat st {};
    const int64_t mtime = ::stat(file.c_str(), &st) == 0
                              ? st.st_mtim.tv_sec * 1'000'000'000LL + st.st_mtim.tv_nsec
                              : 0;
    Entry& e = cache[file.filename().string()];
    if (e.mtime_ns == mtime && e.size == static_cast<uintmax_t>(st.st_size) &&
        (e.reader || !e.error.empty()))
      return e;
    e = Entry{};
    e.mtime_ns = mtime;
    e.size = static_cast<uintmax_t>(st.st_size);
    try {
      e.reader = std::make_unique<dataset::EpisodeReader>(file);
    } catch (const std::exception& ex) {
      e.error = ex.what();
    }
    return e;
  }

  // mutex held.
  const json& summary(Entry& e) {
    if (!e.summary) {
      try {
        e.summary = summary_json(dataset::summarize_episode(*e.reader));
      } catch (const std::exception& ex) {
        e.summary = json(nullptr);
        e.error = ex.what();
      }
    }
    return *e.summary;
  }

  // mutex held.
  const validation::EpisodeReport& report(Entry& e, const fs::path& file) {
    if (!e.report) e.report = validation::validate_episode(file, options.validate);
    return *e.report;
  }

  json list_entry(const fs::path& file) {
    std::lock_guard lock(mutex);
    Entry& e = open(file);
    json j = {{"file", file.filename().string()}, {"size_bytes", e.size}};
    j["summary"] = e.reader ? summary(e) : json(nullptr);
    j["error"] = e.error.empty() ? json(nullptr) : json(e.error);
    if (e.report) {
      j["errors"] = e.report->errors();
      j["warnings"] = e.report->warnings();
    } else {
      j["errors"] = j["warnings"] = nullptr;  // not validated yet: /api/findings
    }
    return j;
  }

  json findings(const fs::path& file) {
    std::lock_guard lock(mutex);
    Entry& e = open(file);
    const auto& rep = report(e, file);
    json j = {{"file", file.filename().string()},
              {"errors", rep.errors()},
              {"warnings", rep.warnings()},
              {"findings", json::array()}};
    // Worst first, each with the time of its row when it names one.
    std::vector<const validation::Finding*> order;
    for (const auto& f : rep.findings) order.push_back(&f);
    std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) {
      return a->severity == validation::Severity::kError &&
             b->severity != validation::Severity::kError;
    });
    for (const auto* f : order) {
      json fj = finding_json(*f);
      fj["t_s"] = e.reader ? row_time(*e.reader, f->where, f->row) : json(nullptr);
      j["findings"].push_back(std::move(fj));
    }
    return j;
  }

  // The time of `row` of dataset `where` since the episode's first frame [s]; null when unknown.
  static json row_time(const dataset::EpisodeReader& r, const std::string& where, int64_t row) {
    if (row < 0 || r.num_frames() == 0) return nullptr;
    const int64_t t0 = r.frame_times().front();
    std::vector<int64_t> t;
    if (where.starts_with(dataset::path::kProprio))
      t = r.stream_times(dataset::Stream::kProprio);
    else if (where.starts_with(dataset::path::kCommand))
      t = r.stream_times(dataset::Stream::kCommand);
    else if (where.starts_with(dataset::path::kTeleop))
      t = r.stream_times(dataset::Stream::kTeleop);
    else if (where.starts_with("/observations") || where == dataset::path::kAction ||
             where == dataset::path::kLocoCommand || where == dataset::path::kActionWeight)
      t = r.frame_times();
    if (row >= static_cast<int64_t>(t.size())) return nullptr;
    return seconds(t[row], t0);
  }

  json episode(const fs::path& file) {
    std::lock_guard lock(mutex);
    Entry& e = open(file);
    json j = {{"file", file.filename().string()}, {"size_bytes", e.size}};
    if (!e.reader) {
      j["error"] = e.error;
      return j;
    }
    const auto& r = *e.reader;
    // The attributes only (omnidp info's summary, in /api/episodes, reads all the joint states:
    // the player must not wait for it).
    const auto& a = r.attributes();
    j["attributes"] = attributes_json(a);
    j["error"] = nullptr;
    try {
      series(r, j);
    } catch (const std::exception& ex) {
      j["error"] = ex.what();  // what was read so far stays
    }
    return j;
  }

  void series(const dataset::EpisodeReader& r, json& j) {
    namespace p = dataset::path;
    const int64_t n = r.num_frames();
    const auto& t = r.frame_times();
    const int64_t t0 = n ? t.front() : 0;
    const int64_t stride =
        std::max<int64_t>(1, (n + static_cast<int64_t>(options.max_series_rows) - 1) /
                                 static_cast<int64_t>(options.max_series_rows));
    j["joint_names"] = r.joint_names();
    j["action_names"] = r.action_names();
    j["stride"] = stride;
    json ts = json::array(), frame_t = json::array();
    for (int64_t i = 0; i < n; ++i) frame_t.push_back(seconds(t[i], t0));
    for (int64_t i = 0; i < n; i += stride) ts.push_back(seconds(t[i], t0));
    j["frames"] = {{"t_s", frame_t}};
    j["t_s"] = ts;
    auto cols = [&](const char* ds) {
      const auto s = r.shape(ds);
      return s.size() > 1 ? static_cast<size_t>(s[1]) : size_t{1};
    };
    std::vector<double> raw_pts, cropped;
    if (r.has_dataset(p::kLidarRawPoints)) {
      raw_pts = r.read_doubles(p::kLidarRawPoints, 0, n);
      cropped = r.read_doubles(p::kLidarCroppedPoints, 0, n);
      j["frames"]["raw_points"] = raw_pts;
      j["frames"]["cropped_points"] = cropped;
    }
    const auto q = r.read_doubles(p::kQpos, 0, n);
    j["qpos"] = thinned(q, n, cols(p::kQpos), stride);
    j["action"] = thinned(r.read_doubles(p::kAction, 0, n), n, cols(p::kAction), stride);
    j["loco"] = thinned(r.read_doubles(p::kLocoCommand, 0, n), n, cols(p::kLocoCommand), stride);
    std::vector<double> weight;
    if (r.has_dataset(p::kActionWeight)) {
      weight = r.read_doubles(p::kActionWeight, 0, n);
      j["action_weight"] = thinned(weight, n, cols(p::kActionWeight), stride);
    }
    robot_poses(r, q, stride, j);
    teleop(r, t0, j);
    events(r, t, cropped, weight, cols(p::kActionWeight), j);
  }

  // Per thinned frame: the LiDAR's pose over the floor and both wrists (FK of qpos, the pelvis'
  // tilt from the nearest joint-state IMU sample).
  void robot_poses(const dataset::EpisodeReader& r, const std::vector<double>& q, int64_t stride,
                   json& j) {
    const int64_t n = r.num_frames();
    const auto pt = r.stream_times(dataset::Stream::kProprio);
    std::vector<double> imu;
    if (!pt.empty())
      imu = r.read_doubles(dataset::path::kProprioImuQuat, 0, static_cast<int64_t>(pt.size()));
    json poses = json::array(), wrists = json::array();
    robot::RobotState s;
    for (int64_t i = 0; i < n; i += stride) {
      for (size_t k = 0; k < s.q.size(); ++k) s.q[k] = q[i * s.q.size() + k];
      s.imu_quat = {1, 0, 0, 0};
      if (!pt.empty()) {
        const auto it = std::lower_bound(pt.begin(), pt.end(), r.frame_times()[i]);
        const size_t row = std::min<size_t>(it - pt.begin(), pt.size() - 1);
        for (int c = 0; c < 4; ++c) s.imu_quat[c] = imu[row * 4 + c];
      }
      const auto v = view::robot_view(robot, fk, s, {}, {}, {});
      json T = json::array();
      for (int k = 0; k < 16; ++k) T.push_back(number_or_null(v.floor_T_lidar.matrix().data()[k]));
      poses.push_back(std::move(T));
      json w = json::array();
      for (int a = 0; a < 2; ++a)
        for (int c = 0; c < 3; ++c) w.push_back(number_or_null(v.arm[a][3][c]));
      wrists.push_back(std::move(w));
    }
    j["floor_T_lidar"] = poses;
    j["wrists"] = wrists;  // per row: left x y z, right x y z in F [m]
  }

  // /raw/teleop binned: ik_ok share and the largest latencies per bin.
  void teleop(const dataset::EpisodeReader& r, int64_t t0, json& j) {
    const auto tt = r.stream_times(dataset::Stream::kTeleop);
    json out = {{"t_s", json::array()}, {"ik_ok", json::array()}, {"latency_ms", json::array()}};
    if (!tt.empty()) {
      const int64_t m = static_cast<int64_t>(tt.size());
      const auto ok = r.read_doubles(dataset::path::kTeleopIkOk, 0, m);
      const auto lat = r.read_doubles(dataset::path::kTeleopLatency, 0, m);
      const int64_t bin =
          std::max<int64_t>(1, (m + static_cast<int64_t>(options.max_raw_rows) - 1) /
                                   static_cast<int64_t>(options.max_raw_rows));
      for (int64_t b = 0; b < m; b += bin) {
        const int64_t e = std::min(m, b + bin);
        double share = 0;
        std::array<double, 3> worst{0, 0, 0};
        for (int64_t i = b; i < e; ++i) {
          share += ok[i];
          for (int c = 0; c < 3; ++c) worst[c] = std::max(worst[c], lat[i * 3 + c] * 1e-6);
        }
        out["t_s"].push_back(seconds(tt[b], t0));
        out["ik_ok"].push_back(share / static_cast<double>(e - b));
        out["latency_ms"].push_back(worst);
      }
      out["bin_rows"] = bin;
    }
    j["teleop"] = out;
  }

  // Data-quality events for the timeline: frame gaps, joint-state gaps, sparse frames, spans of
  // action_weight below 1.
  void events(const dataset::EpisodeReader& r, const std::vector<int64_t>& t,
              const std::vector<double>& cropped, const std::vector<double>& weight,
              size_t weight_cols, json& j) {
    json ev = json::array();
    const int64_t t0 = t.empty() ? 0 : t.front();
    const auto& vo = options.validate;
    const double gap_ns = vo.frame_gap_factor * 1e9 / vo.nominal_frame_hz;
    for (size_t i = 1; i < t.size(); ++i)
      if (seconds(t[i], t[i - 1]) * 1e9 > gap_ns)
        ev.push_back({{"kind", "frame gap"},
                      {"t_s", seconds(t[i - 1], t0)},
                      {"duration_s", seconds(t[i], t[i - 1])},
                      {"frames", 0},
                      {"text", "no LiDAR frame for " + ms_text(seconds(t[i], t[i - 1])) + " ms"}});
    const auto pt = r.stream_times(dataset::Stream::kProprio);
    int told = 0, more = 0;
    for (size_t i = 1; i < pt.size(); ++i)
      if (seconds(pt[i], pt[i - 1]) * 1e9 > static_cast<double>(vo.proprio_gap_ns)) {
        if (told++ >= 200) {
          ++more;
          continue;
        }
        ev.push_back(
            {{"kind", "joint-state gap"},
             {"t_s", seconds(pt[i - 1], t0)},
             {"duration_s", seconds(pt[i], pt[i - 1])},
             {"frames", 0},
             {"text", "no rt/lowstate for " + ms_text(seconds(pt[i], pt[i - 1])) + " ms"}});
      }
    if (more > 0) j["events_left_out"] = more;
    const double ppf = r.attributes().points_per_frame;
    if (!cropped.empty())
      spans(
          t, t0, [&](size_t i) { return cropped[i] < ppf; }, "sparse frames",
          "fewer points than the frame's count within the crop (resampled)", ev);
    if (!weight.empty())
      spans(
          t, t0,
          [&](size_t i) {
            for (size_t c = 0; c < weight_cols; ++c)
              if (weight[i * weight_cols + c] < 1) return true;
            return false;
          },
          "weight < 1", "the arm command blended below full weight (ramp or hand-back)", ev);
    j["events"] = ev;
  }

  std::string frame(const fs::path& file, int64_t k) {
    std::lock_guard lock(mutex);
    Entry& e = open(file);
    if (!e.reader) throw std::runtime_error(e.error);
    const auto& r = *e.reader;
    if (k < 0 || k >= r.num_frames())
      throw std::out_of_range("frame " + std::to_string(k) + " of " +
                              std::to_string(r.num_frames()));
    std::vector<float> xyz(static_cast<size_t>(r.attributes().points_per_frame) * 3);
    r.read_points(k, xyz);
    std::string out;
    view::encode_cloud(view::CloudKind::kCropped, r.frame_times()[k], xyz, xyz.size() / 3,
                       static_cast<float>(r.attributes().crop_radius_m), out);
    return out;
  }
};

DatasetBrowser::DatasetBrowser(fs::path root, BrowserOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (!fs::exists(root)) throw std::runtime_error(root.string() + ": no such file or directory");
  impl_->root = std::move(root);
  impl_->is_dir = fs::is_directory(impl_->root);
  impl_->options = options;
}

DatasetBrowser::~DatasetBrowser() = default;

json DatasetBrowser::episodes() {
  json j = {{"root", impl_->root.string()}, {"episodes", json::array()}};
  for (const auto& f : impl_->files()) j["episodes"].push_back(impl_->list_entry(f));
  return j;
}

json DatasetBrowser::episode(const std::string& name) {
  const auto f = impl_->find(name);
  if (!f) throw std::out_of_range("no episode " + name);
  return impl_->episode(*f);
}

std::string DatasetBrowser::frame(const std::string& name, int64_t k) {
  const auto f = impl_->find(name);
  if (!f) throw std::out_of_range("no episode " + name);
  return impl_->frame(*f, k);
}

std::optional<xr::HttpAnswer> DatasetBrowser::answer(const xr::http::Request& req) {
  auto text = [](const char* status, const std::string& body) {
    return xr::HttpAnswer{status, "text/plain", body + "\n"};
  };
  const auto dump = [](const json& j) {
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
  };
  const std::string name = xr::http::query_param(req.target, "name");
  try {
    if (req.path == "/api/episodes")
      return xr::HttpAnswer{"200 OK", "application/json", dump(episodes())};
    if (req.path != "/api/episode" && req.path != "/api/findings" && req.path != "/api/frame")
      return std::nullopt;
    if (name.empty() || name.find('/') != std::string::npos || name.find('%') != std::string::npos)
      return text("400 Bad Request", "name: an episode file name of this dataset");
    const auto file = impl_->find(name);
    if (!file) return text("404 Not Found", "no episode " + name);
    if (req.path == "/api/episode")
      return xr::HttpAnswer{"200 OK", "application/json", dump(impl_->episode(*file))};
    if (req.path == "/api/findings")
      return xr::HttpAnswer{"200 OK", "application/json", dump(impl_->findings(*file))};
    const std::string k = xr::http::query_param(req.target, "k");
    int64_t index = -1;
    try {
      size_t used = 0;
      index = std::stoll(k, &used);
      if (used != k.size()) index = -1;
    } catch (const std::exception&) {
      index = -1;
    }
    if (index < 0) return text("400 Bad Request", "k: a frame index (0, 1, ...)");
    return xr::HttpAnswer{"200 OK", "application/octet-stream", impl_->frame(*file, index)};
  } catch (const std::out_of_range& e) {
    return text("404 Not Found", e.what());
  }
}

}  // namespace omnidp::browse
