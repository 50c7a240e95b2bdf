#pragma once
// Where each stored point-cloud chunk of an episode lies in its file, to copy the bytes without
// reading them through HDF5 (the exporters' chunk copy). HDF5 1.10 has no chunk iterator and
// its H5Dget_chunk_info_by_coord walks the chunk index from the start (linear per chunk), so the
// locator opens the file a second time through a small read-only file driver of its own: while
// a chunk is located, the driver records the one raw-data read that H5Dread_chunk asks of it
// (address and size) instead of performing it. Metadata is read normally.

#include <cstdint>
#include <filesystem>
#include <memory>

namespace omnidp::dataset {

/// One stored chunk in the file.
struct PointChunkLocation {
  uint64_t offset = 0;       // [bytes] from the start of the file
  uint64_t size = 0;         // [bytes] stored
  uint32_t filter_mask = 0;  // HDF5: bit i set = filter i of the pipeline was skipped
};

class PointChunkLocator {
 public:
  /// Opens `file` read-only. Throws EpisodeError naming it.
  explicit PointChunkLocator(const std::filesystem::path& file);
  ~PointChunkLocator();
  PointChunkLocator(const PointChunkLocator&) = delete;
  PointChunkLocator& operator=(const PointChunkLocator&) = delete;

  /// Frame k's chunk of /observations/point_cloud: reading `size` bytes at `offset` of the file
  /// gives what EpisodeReader::read_point_chunk(k) returns. Throws FormatError naming the file
  /// and frame when the chunk is missing or HDF5 did not read it as one block.
  PointChunkLocation locate(int64_t k);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::dataset
