#include "omnidp/dataset/episode_summary.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>

#include "omnidp/dataset/format.hpp"

namespace omnidp::dataset {

StreamStats stream_stats(const std::string& name, std::span<const int64_t> t_ns) {
  StreamStats s;
  s.name = name;
  s.count = static_cast<int64_t>(t_ns.size());
  if (t_ns.size() < 2) return s;
  std::vector<int64_t> dt(t_ns.size() - 1);
  for (size_t i = 1; i < t_ns.size(); ++i) dt[i - 1] = t_ns[i] - t_ns[i - 1];
  s.duration_s = static_cast<double>(t_ns.back() - t_ns.front()) * 1e-9;
  s.rate_hz = s.duration_s > 0 ? static_cast<double>(s.count - 1) / s.duration_s : 0.0;
  s.max_gap_s = static_cast<double>(*std::max_element(dt.begin(), dt.end())) * 1e-9;
  std::vector<int64_t> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const int64_t median = sorted[sorted.size() / 2];
  s.gaps = std::count_if(dt.begin(), dt.end(), [&](int64_t d) { return d > 2 * median; });
  return s;
}

EpisodeSummary summarize_episode(const EpisodeReader& reader) {
  EpisodeSummary out;
  out.file = reader.path().string();
  out.attributes = reader.attributes();
  out.num_frames = reader.num_frames();
  out.duration_s =
      static_cast<double>(out.attributes.end_time_ns - out.attributes.start_time_ns) * 1e-9;
  out.streams.push_back(stream_stats("frames", reader.frame_times()));
  out.streams.push_back(stream_stats("proprio", reader.stream_times(Stream::kProprio)));
  out.streams.push_back(stream_stats("command", reader.stream_times(Stream::kCommand)));
  out.streams.push_back(stream_stats("teleop", reader.stream_times(Stream::kTeleop)));

  const auto& names = reader.joint_names();
  out.joints.resize(names.size());
  for (size_t j = 0; j < names.size(); ++j) {
    out.joints[j].name = names[j];
    out.joints[j].min = std::numeric_limits<double>::infinity();
    out.joints[j].max = -std::numeric_limits<double>::infinity();
  }
  const int64_t rows = reader.num_rows(Stream::kProprio);
  constexpr int64_t kBlock = 5000;
  for (int64_t r0 = 0; r0 < rows; r0 += kBlock) {
    const int64_t n = std::min(kBlock, rows - r0);
    const auto q = reader.read_doubles(path::kProprioQ, r0, n);
    for (int64_t r = 0; r < n; ++r)
      for (int j = 0; j < kNumJoints; ++j) {
        const double v = q[r * kNumJoints + j];
        out.joints[j].min = std::min(out.joints[j].min, v);
        out.joints[j].max = std::max(out.joints[j].max, v);
      }
  }
  if (rows == 0)
    for (auto& j : out.joints) j.min = j.max = std::numeric_limits<double>::quiet_NaN();

  std::error_code ec;
  out.file_bytes = std::filesystem::file_size(reader.path(), ec);
  for (const auto& s : reader.storage()) {
    out.logical_bytes += s.logical_bytes;
    out.stored_bytes += s.stored_bytes;
    if (s.path == path::kPointCloud) {
      out.point_cloud_logical_bytes = s.logical_bytes;
      out.point_cloud_stored_bytes = s.stored_bytes;
    }
  }
  return out;
}

}  // namespace omnidp::dataset
