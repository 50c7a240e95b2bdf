#pragma once
// Constants of the episode format, version 1 (docs/format.md).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "omnidp/dataset/schema.hpp"
#include "omnidp/g1_layout.hpp"

namespace omnidp::dataset {

inline constexpr std::string_view kFormatName = "omnidp.episode";
inline constexpr int kFormatVersion = 1;
inline constexpr std::string_view kRobotName = "unitree_g1_29dof_dex3";
inline constexpr std::string_view kLidarModel = "livox_mid360";

// The joint layout (omnidp/g1_layout.hpp): 29 body + 7 left hand + 7 right hand.
using g1::kLocoDim;  // vx [m/s], vy [m/s], dyaw [rad/s], height [m]
using g1::kNumJoints;
inline constexpr int kNumActions = g1::kNumUpperBody;               // targets of joints 15..42
inline constexpr int kFirstActionJoint = g1::kFirstUpperBodyJoint;  // action[i]: qpos[15 + i]
inline constexpr int kPoseDim = 7;                                  // x, y, z [m], qw, qx, qy, qz
inline constexpr int kIkDim = g1::kNumArmTargets;  // left arm 15..21, right arm 22..28
inline constexpr int kDefaultPointsPerFrame = 4096;
inline constexpr double kDefaultCropRadiusM = 1.3;
/// qpos at a frame is interpolated only between joint-state rows at most this far apart [ns]
/// (one LiDAR period); inside a longer silence, or this far beyond either end of the joint-state
/// stream, the frame's qpos row is NaN: the robot's joints were not measured then.
inline constexpr int64_t kMaxQposGapNs = 100'000'000;

// Dataset paths and the table of every dataset: omnidp/dataset/schema.hpp.

/// "episode_000003.h5" for index 3.
std::string episode_file_name(int index);

/// Index N of "episode_NNNNNN.h5" or "episode_NNNNNN.h5.partial"; nullopt for any other name.
std::optional<int> parse_episode_index(std::string_view file_name);

/// True for "episode_NNNNNN.h5.partial".
bool is_partial_file_name(std::string_view file_name);

/// Index N of "episode_NNNNNN.h5.recovering" or ".h5.compacting": the working copy of a recovery
/// or a finalize in progress (or interrupted); nullopt for any other name.
std::optional<int> temporary_file_index(std::string_view file_name);

/// Smallest index larger than every episode index present in `dir` (finished, partial or a
/// temporary copy), so nothing is ever overwritten. 0 for an empty or missing directory.
int next_free_episode_index(const std::filesystem::path& dir);

/// "omnidp <version>".
std::string created_by();

}  // namespace omnidp::dataset
