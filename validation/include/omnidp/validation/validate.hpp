#pragma once
// Is an episode fit for training? Named rules beyond opening the file: the format contract, time,
// gaps, limits, finiteness, point clouds, frame alignment, labels; and for a directory, leftover
// partial files and episode indices. Every problem is a finding; nothing throws for bad data.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace omnidp::validation {

enum class Severity { kError, kWarning };
const char* to_string(Severity s);

/// One rule (docs/validation.md lists them all).
struct Rule {
  const char* id;  // e.g. "frames.gap"
  Severity severity;
  const char* summary;  // what it checks
};
/// Every rule, in the order they run.
const std::vector<Rule>& rules();

struct Finding {
  std::string rule;  // a Rule id
  Severity severity = Severity::kError;
  std::string file;     // episode file name (or the directory for directory rules)
  std::string where;    // dataset or attribute, e.g. /observations/t_ns; may be empty
  int64_t row = -1;     // first offending row, -1 when not about a row
  std::string message;  // one line
  /// "episode_000003.h5: /observations/t_ns row 17: frame gap of 0.31 s [frames.gap]"
  std::string line() const;
};

struct ValidateOptions {
  double frame_gap_factor = 1.5;           // frame interval above this × the nominal period
  double nominal_frame_hz = 10.0;          // MID-360 frames
  int64_t proprio_gap_ns = 10'000'000;     // joint-state gaps longer than this
  double limit_tolerance_rad = 0.05;       // qpos / action beyond URDF limits by more than this
  double alignment_tolerance = 1e-6;       // qpos vs interpolated raw q [rad]
  int64_t sync_tolerance_ns = 20'000'000;  // a frame needs a joint-state sample this close
  int max_findings_per_rule = 1;           // per file; the rest are counted in the message
};

struct EpisodeReport {
  std::filesystem::path file;
  std::vector<Finding> findings;
  bool readable = false;
  int64_t frames = 0, proprio = 0, commands = 0, teleop = 0;
  double duration_s = 0, frame_hz = 0, proprio_hz = 0;
  double max_sync_error_ms = 0;
  double ik_ok_fraction = -1;  // -1: no teleop rows
  int success = -1;
  std::string status;
  int errors() const;
  int warnings() const;
  bool ok() const { return errors() == 0; }
};

/// Checks one episode file.
EpisodeReport validate_episode(const std::filesystem::path& file,
                               const ValidateOptions& options = {});

struct DatasetReport {
  std::filesystem::path path;
  std::vector<EpisodeReport> episodes;
  std::vector<Finding> findings;  // directory rules (partials, indices)
  int errors() const;
  int warnings() const;
};

/// A file, or every episode_*.h5 in a directory plus the directory rules. Progress goes to
/// `progress` (may be null) as "k/n name".
DatasetReport validate_path(const std::filesystem::path& path, const ValidateOptions& options = {},
                            void (*progress)(int done, int total,
                                             const std::string& name) = nullptr);

/// The report as JSON text.
std::string to_json(const DatasetReport& report);

}  // namespace omnidp::validation
