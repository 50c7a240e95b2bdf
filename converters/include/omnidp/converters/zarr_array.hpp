#pragma once
// A zarr v2 directory-store array writer: C-order chunks along the first dimension and .zarray
// metadata exactly as zarr-python 2 writes them (sorted keys, 4-space indent). Chunks are either
// Blosc-compressed here, or arrive encoded already as numcodecs' Shuffle filter + Zstd compressor
// would encode them (HDF5's shuffle + zstd chunks are such bytes: copied without a decode).
// Enough for the DP3 / iDP3 ReplayBuffer layout.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace omnidp::converters {

enum class ZarrDtype { kFloat32, kFloat64, kInt64, kUint8 };
size_t dtype_size(ZarrDtype t);

struct ZarrArrayOptions {
  ZarrDtype dtype = ZarrDtype::kFloat32;
  std::vector<uint64_t> row_shape;  // shape of one row (the dimensions after the first)
  uint64_t chunk_rows = 100;        // rows per chunk (DP3's convert script uses 100)
  std::string cname = "zstd";       // Blosc compressor
  int clevel = 3;
  int shuffle = 1;  // 0 none, 1 byte, 2 bit
  // Chunks handed over encoded (write_encoded_chunk): filters [shuffle(elementsize = dtype size)],
  // compressor zstd at `clevel` (the level numcodecs would encode new chunks with). cname and
  // shuffle are then unused.
  bool shuffle_zstd = false;
};

/// Writes `{"zarr_format": 2}` into dir/.zgroup (creating dir).
void write_zarr_group(const std::filesystem::path& dir);

class ZarrArrayWriter {
 public:
  /// Creates the array directory. Throws std::runtime_error naming the path.
  ZarrArrayWriter(std::filesystem::path dir, ZarrArrayOptions options);

  size_t row_bytes() const { return row_bytes_; }
  uint64_t chunk_rows() const { return options_.chunk_rows; }
  /// Appends rows (row_bytes() each, C order); every full chunk is compressed and written here.
  void append(const void* rows, uint64_t n);
  /// Compresses and writes chunk `index` from `rows` rows of raw data (padded to a full chunk
  /// with zeros, as zarr stores edge chunks). Thread-safe: chunks may be written in parallel.
  void write_chunk(uint64_t index, const void* data, uint64_t rows) const;
  /// Writes chunk `index` as given: bytes already encoded by the array's codecs (shuffle_zstd).
  /// Thread-safe.
  void write_encoded_chunk(uint64_t index, const void* bytes, size_t size) const;
  /// The same, the bytes being `size` bytes at `offset` of the open file `fd`, copied in the
  /// kernel (copy_file_range; a read and a write where the file system refuses). Thread-safe.
  void copy_encoded_chunk(uint64_t index, int fd, uint64_t offset, uint64_t size) const;
  /// Writes the pending partial chunk (append mode) and .zarray with `total_rows` (default:
  /// the rows appended).
  void finish(int64_t total_rows = -1);
  uint64_t rows() const { return rows_; }
  uint64_t bytes_written() const { return bytes_written_; }

 private:
  std::filesystem::path chunk_path(uint64_t index) const;  // the chunk's file in the store
  std::filesystem::path dir_;
  ZarrArrayOptions options_;
  size_t row_bytes_ = 0;
  uint64_t rows_ = 0;
  std::vector<uint8_t> pending_;  // rows of the chunk being filled (append mode)
  mutable uint64_t bytes_written_ = 0;
};

}  // namespace omnidp::converters
