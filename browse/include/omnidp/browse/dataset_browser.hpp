#pragma once
// What `omnidp view`'s pages ask for, answered from the episode files (docs/view.md):
//   GET /api/episodes                 every episode: omnidp info's summary + validation counts
//   GET /api/episode?name=FILE        one episode: attributes, per-frame series, findings, events
//   GET /api/frame?name=FILE&k=K      one LiDAR frame as a binary cloud message (view_messages.hpp)
// Only names of episodes in the browsed directory are opened (no paths). All HDF5 access is under
// one lock (Debian's HDF5 is not thread-safe); readers and validation reports are kept per file
// until the file changes.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omnidp/dataset/episode_summary.hpp"
#include "omnidp/validation/validate.hpp"
#include "omnidp/xr/webxr_server.hpp"

namespace omnidp::browse {

/// omnidp info --json of one episode.
nlohmann::json summary_json(const dataset::EpisodeSummary& summary);

/// The episode files of a directory (episode_*.h5, their .partial, other *.h5), sorted.
std::vector<std::filesystem::path> episode_files(const std::filesystem::path& dir);

struct BrowserOptions {
  validation::ValidateOptions validate;
  size_t max_series_rows = 4000;  // longer per-frame series are thinned to this (every k-th)
  size_t max_raw_rows = 4000;     // raw streams (teleop, proprio gaps) binned to this many
};

class DatasetBrowser {
 public:
  /// `root`: a dataset directory or one episode file. Throws std::runtime_error when it does not
  /// exist.
  explicit DatasetBrowser(std::filesystem::path root, BrowserOptions options = {});
  ~DatasetBrowser();
  DatasetBrowser(const DatasetBrowser&) = delete;
  DatasetBrowser& operator=(const DatasetBrowser&) = delete;

  /// The answer to one of the API paths above; nullopt for another path. 400 for a bad query,
  /// 404 for an unknown episode or frame. Any thread.
  std::optional<xr::HttpAnswer> answer(const xr::http::Request& request);

  /// {"root", "episodes": [{"file", "summary" (omnidp info's, or null), "error" (null or what
  /// could not be read), "errors", "warnings", "findings": [...]}]}
  nlohmann::json episodes();
  /// {"file", "attributes", "error", "frames": {"t_s", "raw_points", "cropped_points"},
  ///  "stride", "qpos", "action", "loco", "action_weight", "teleop": {"t_s","ik_ok","latency_ms"},
  ///  "events": [{"kind","t_s","duration_s","text"}], "joint_names", "action_names"}
  /// Whatever could be read is there; "error" says what could not.
  nlohmann::json episode(const std::string& name);
  /// Frame `k`'s points as a cropped cloud message. Throws std::out_of_range for k.
  std::string frame(const std::string& name, int64_t k);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The page `omnidp view` serves at / (browse/web/viewer.html, compiled in).
std::string_view viewer_page();

}  // namespace omnidp::browse
