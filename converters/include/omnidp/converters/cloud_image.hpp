#pragma once
// A LiDAR frame drawn as a small image: a camera stand-in for trainers whose loaders need one
// (ACT's backbone, DP3's RealDexDataset). Pure: no I/O.
//
// Frames: points are in the MID-360's own frame. The G1's head MID-360 is mounted upside down
// (its link turned π about x): sensor x points forward, y to the robot's right, z down. Both
// images undo that turn, so that up in the image is up for the robot (-z of the sensor) and the
// robot's left is on the image's left (-y of the sensor is left).

#include <cstdint>
#include <span>
#include <string>

namespace omnidp::converters {

enum class CloudImageKind {
  kNone,
  // Pinhole view from the sensor along its +x, 120° horizontal and vertical field of view.
  // Grey = nearness: 255 at the sensor, 1 at range_m; 0 where no point lands (nearest wins).
  kEgoDepth,
  // Looking down on the sensor: an orthographic square of 2 range_m, forward = up in the image,
  // the sensor in the centre. Grey = height above the sensor's plane: 1 at -range_m, 255 at
  // +range_m; 0 where no point lands (the highest wins).
  kTop,
};

struct CloudImageOptions {
  CloudImageKind kind = CloudImageKind::kEgoDepth;
  int size_px = 84;      // height = width [px] (DP3's real-robot images are 84 × 84)
  double range_m = 1.3;  // the crop radius: points beyond it are left out [m]
  void validate() const;
};

/// Draws `xyz` (n × 3 floats [m], LiDAR frame) into `rgb` (size_px × size_px × 3 bytes, rows top
/// to bottom, R = G = B). Non-finite points are left out.
void render_cloud_image(std::span<const float> xyz, const CloudImageOptions& options,
                        std::span<uint8_t> rgb);

/// "ego-depth" | "top" | "none" <-> kind. Throws std::invalid_argument naming the choices.
CloudImageKind parse_cloud_image_kind(const std::string& text);
std::string to_text(CloudImageKind kind);

}  // namespace omnidp::converters
