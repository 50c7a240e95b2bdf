#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "omnidp/browse/dataset_browser.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_summary.hpp"
#include "omnidp/dataset/format.hpp"

namespace omnidp::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string mb(uint64_t bytes) { return fmt("%.2f MB", static_cast<double>(bytes) / 1e6); }

std::string utc(int64_t t_ns) {
  const std::time_t s = static_cast<std::time_t>(t_ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

double ratio(uint64_t stored, uint64_t logical) {
  return logical ? static_cast<double>(stored) / static_cast<double>(logical) : 0.0;
}

// "12034 packets; 3 rejected (2 crc mismatch, 1 too short); 5 absurd points, 0 late, 0 lost
// packets"
std::string lidar_input_line(const std::string& text) {
  try {
    const json j = json::parse(text);
    std::ostringstream out;
    out << j.value("packets", uint64_t{0}) << " packets";
    uint64_t rejected = 0;
    std::string kinds;
    const json by_kind =
        j.value("packets_rejected", json::object());  // items() of a temporary would dangle
    for (const auto& [kind, n] : by_kind.items()) {
      if (!n.is_number_unsigned() || n.get<uint64_t>() == 0) continue;
      rejected += n.get<uint64_t>();
      std::string k = kind;
      std::replace(k.begin(), k.end(), '_', ' ');
      kinds += (kinds.empty() ? "" : ", ") + std::to_string(n.get<uint64_t>()) + " " + k;
    }
    out << ", " << rejected << " rejected" << (kinds.empty() ? "" : " (" + kinds + ")");
    out << (j.value("crc_checked", 0) ? " (CRC checked)" : " (CRC not checked)");
    out << "; " << j.value("absurd_points", uint64_t{0}) << " absurd points, "
        << j.value("late_points", uint64_t{0}) << " late points, "
        << j.value("lost_packets", uint64_t{0}) << " lost packets";
    if (j.value("sensor_clock_restarts", uint64_t{0}))
      out << "; the sensor's clock started again " << j.value("sensor_clock_restarts", uint64_t{0})
          << " time(s)";
    return out.str();
  } catch (const json::exception&) {
    return text;
  }
}

json to_json(const dataset::EpisodeSummary& s) { return browse::summary_json(s); }

void print_episode(const dataset::EpisodeSummary& s) {
  const auto& a = s.attributes;
  std::cout << fs::path(s.file).filename().string() << "  status=" << a.status
            << "  success=" << a.success << "  sim=" << (a.sim ? 1 : 0) << "\n";
  std::cout << "  task: \"" << a.task << "\"  operator: \"" << a.operator_name << "\"\n";
  if (!a.notes.empty()) std::cout << "  notes: \"" << a.notes << "\"\n";
  if (!a.lidar_input.empty())
    std::cout << "  LiDAR input: " << lidar_input_line(a.lidar_input) << "\n";
  std::cout << "  robot " << a.robot << ", " << a.lidar_model << ", crop " << a.crop_radius_m
            << " m, " << a.points_per_frame << " points/frame ("
            << (a.lidar_precision.empty() ? "float32" : a.lidar_precision) << "), " << a.created_by
            << "\n";
  std::cout << "  start " << utc(a.start_time_ns) << "  duration " << fmt("%.2f s", s.duration_s)
            << "  frames " << s.num_frames << "\n";
  std::cout << "  stream       rows      rate    max gap   gaps(>2x median)\n";
  for (const auto& st : s.streams) {
    char line[160];
    std::snprintf(line, sizeof line, "  %-8s %8lld %9.2f Hz %8.3f s %6lld\n", st.name.c_str(),
                  static_cast<long long>(st.count), st.rate_hz, st.max_gap_s,
                  static_cast<long long>(st.gaps));
    std::cout << line;
  }
  std::cout << "  size " << mb(s.file_bytes) << "; datasets " << mb(s.logical_bytes) << " raw -> "
            << mb(s.stored_bytes) << " stored (ratio "
            << fmt("%.3f", ratio(s.stored_bytes, s.logical_bytes)) << "); point cloud ratio "
            << fmt("%.3f", ratio(s.point_cloud_stored_bytes, s.point_cloud_logical_bytes)) << "\n";
  std::cout << "  joint range [rad] (from /raw/proprio/q):\n";
  for (const auto& j : s.joints) {
    char line[160];
    std::snprintf(line, sizeof line, "    %-28s %9.4f .. %9.4f\n", j.name.c_str(), j.min, j.max);
    std::cout << line;
  }
}

using browse::episode_files;

}  // namespace

int print_info(const std::vector<std::string>& targets, bool as_json) {
  json all = json::array();
  int unreadable = 0;
  for (const auto& target : targets) {
    const fs::path p(target);
    if (!fs::exists(p)) {
      std::cerr << "omnidp info: " << target << ": no such file or directory\n";
      ++unreadable;
      continue;
    }
    if (!fs::is_directory(p)) {
      try {
        const auto s = dataset::summarize_episode(dataset::EpisodeReader(p));
        if (as_json)
          all.push_back(to_json(s));
        else
          print_episode(s);
      } catch (const std::exception& e) {
        std::cerr << "omnidp info: " << e.what() << "\n";
        if (as_json) all.push_back({{"file", p.string()}, {"error", e.what()}});
        ++unreadable;
      }
      continue;
    }
    // A directory: one line per episode, then totals.
    int64_t frames = 0, ok = 0, bad = 0;
    double seconds = 0;
    uint64_t bytes = 0;
    json dir = {{"directory", p.string()}, {"episodes", json::array()}};
    if (!as_json)
      std::cout
          << "episode               status     success  frames  duration      size  ratio  task\n";
    for (const auto& f : episode_files(p)) {
      try {
        const auto s = dataset::summarize_episode(dataset::EpisodeReader(f));
        ++ok;
        frames += s.num_frames;
        seconds += s.duration_s;
        bytes += s.file_bytes;
        if (as_json) {
          dir["episodes"].push_back(to_json(s));
        } else {
          char line[256];
          std::snprintf(line, sizeof line, "%-21s %-10s %7d %7lld %8.1f s %9s %6.3f  %s\n",
                        f.filename().string().c_str(), s.attributes.status.c_str(),
                        s.attributes.success, static_cast<long long>(s.num_frames), s.duration_s,
                        mb(s.file_bytes).c_str(), ratio(s.stored_bytes, s.logical_bytes),
                        s.attributes.task.c_str());
          std::cout << line;
        }
      } catch (const std::exception& e) {
        ++bad;
        if (as_json)
          dir["episodes"].push_back({{"file", f.string()}, {"error", e.what()}});
        else
          std::cout << f.filename().string() << "  UNREADABLE: " << e.what() << "\n";
      }
    }
    unreadable += static_cast<int>(bad);
    if (as_json) {
      dir["totals"] = {{"episodes", ok},
                       {"unreadable", bad},
                       {"frames", frames},
                       {"duration_s", seconds},
                       {"file_bytes", bytes}};
      all.push_back(dir);
    } else {
      std::cout << ok << " episodes, " << frames << " frames, " << fmt("%.1f s", seconds) << ", "
                << mb(bytes);
      if (bad) std::cout << "; " << bad << " unreadable";
      std::cout << "\n";
    }
  }
  if (as_json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return unreadable == 0 ? 0 : 1;
}

Run add_info(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "info", "Summarise episodes: attributes, streams (rate, gaps), joint ranges, size");
  auto targets = std::make_shared<std::vector<std::string>>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("targets", *targets, "Episode files or dataset directories")->required();
  cmd->add_flag("--json", *as_json, "Machine-readable output on stdout");
  return [targets, as_json]() { return print_info(*targets, *as_json); };
}

}  // namespace omnidp::app
