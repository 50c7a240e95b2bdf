#include "omnidp/converters/zarr_array.hpp"

#include <blosc.h>
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace omnidp::converters {

size_t dtype_size(ZarrDtype t) {
  switch (t) {
    case ZarrDtype::kFloat32:
      return 4;
    case ZarrDtype::kUint8:
      return 1;
    case ZarrDtype::kFloat64:
    case ZarrDtype::kInt64:
      return 8;
  }
  return 8;
}

namespace {
const char* dtype_name(ZarrDtype t) {
  switch (t) {
    case ZarrDtype::kFloat32:
      return "<f4";
    case ZarrDtype::kFloat64:
      return "<f8";
    case ZarrDtype::kInt64:
      return "<i8";
    case ZarrDtype::kUint8:
      return "|u1";
  }
  return "?";
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  if (!f) throw std::runtime_error(path.string() + ": write failed (disk full?)");
}

// zarr-python: json.dumps(meta, indent=4, sort_keys=True, ensure_ascii=True, separators=(",", ":
// "))
std::string zarr_json(const nlohmann::json& j) { return j.dump(4, ' ', true); }
}  // namespace

void write_zarr_group(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create: " + ec.message());
  write_text(dir / ".zgroup", zarr_json({{"zarr_format", 2}}));
}

ZarrArrayWriter::ZarrArrayWriter(std::filesystem::path dir, ZarrArrayOptions options)
    : dir_(std::move(dir)), options_(std::move(options)) {
  // Everything Blosc would refuse (or overflow on) is refused here, naming the option (found by
  // fuzz_zarr_metadata: a bad shuffle failed only at the first chunk, with a garbled message).
  if (options_.chunk_rows == 0) throw std::invalid_argument("zarr: chunk_rows must be > 0");
  if (options_.clevel < 0 || options_.clevel > 9)
    throw std::invalid_argument("zarr: clevel must be 0..9");
  if (options_.shuffle < 0 || options_.shuffle > 2)
    throw std::invalid_argument("zarr: shuffle must be 0 (none), 1 (byte) or 2 (bit)");
  int code = options_.shuffle_zstd ? 0 : -1;
  for (const char* known : {"blosclz", "lz4", "lz4hc", "zlib", "zstd"})
    if (options_.cname == known) code = blosc_compname_to_compcode(known);
  if (code < 0)
    throw std::invalid_argument("zarr: compressor '" + options_.cname +
                                "' is not one Blosc has here (blosclz, lz4, lz4hc, zlib, zstd)");
  // One chunk must fit Blosc's buffer limit (2 GiB less its overhead), without overflow on the way.
  const uint64_t limit = static_cast<uint64_t>(BLOSC_MAX_BUFFERSIZE);
  uint64_t bytes = dtype_size(options_.dtype);
  for (uint64_t d : options_.row_shape) {
    if (d == 0) throw std::invalid_argument("zarr: a row dimension of 0 (nothing to store)");
    if (bytes > limit / d)
      throw std::invalid_argument("zarr: one row would exceed Blosc's 2 GiB chunk limit");
    bytes *= d;
  }
  if (options_.chunk_rows > limit / bytes)
    throw std::invalid_argument("zarr: chunk_rows x row size exceeds Blosc's 2 GiB chunk limit");
  row_bytes_ = static_cast<size_t>(bytes);
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error(dir_.string() + ": cannot create: " + ec.message());
}

std::filesystem::path ZarrArrayWriter::chunk_path(uint64_t index) const {
  std::string key = std::to_string(index);  // "<row chunk>.0.0...": one chunk across each row dim
  for (size_t i = 0; i < options_.row_shape.size(); ++i) key += ".0";
  return dir_ / key;
}

void ZarrArrayWriter::write_encoded_chunk(uint64_t index, const void* bytes, size_t size) const {
  const auto path = chunk_path(index);
  // POSIX calls: a stream's buffer and locale cost more than the write for one chunk.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  const auto* p = static_cast<const char*>(bytes);
  for (size_t put = 0; put < size;) {
    const ssize_t w = ::write(fd, p + put, size - put);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(path.string() +
                               ": write failed (disk full?): " + std::strerror(w < 0 ? e : ENOSPC));
    }
    put += static_cast<size_t>(w);
  }
  if (::close(fd) != 0)
    throw std::runtime_error(path.string() + ": close: " + std::strerror(errno));
  std::atomic_ref<uint64_t>(bytes_written_).fetch_add(size);
}

void ZarrArrayWriter::copy_encoded_chunk(uint64_t index, int fd, uint64_t offset,
                                         uint64_t size) const {
  const auto path = chunk_path(index);
  const int out = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(out);
    throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(e));
  };
  loff_t in_off = static_cast<loff_t>(offset);
  uint64_t left = size;
  while (left > 0) {
    const ssize_t n = ::copy_file_range(fd, &in_off, out, nullptr, left, 0);
    if (n > 0) {
      left -= static_cast<uint64_t>(n);
      continue;
    }
    if (n == 0 && left < size) {
      errno = EIO;
      fail("the source file ends inside the chunk");
    }
    // n == 0 before any byte: some file systems say "nothing copied" instead of refusing.
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EXDEV && errno != ENOSYS && errno != EINVAL && errno != EOPNOTSUPP)
      fail("copy (disk full?)");
    // Refused (another file system, an old kernel): a read and a write.
    std::vector<char> buf(left);
    for (uint64_t got = 0; got < left;) {
      const ssize_t r = ::pread(fd, buf.data() + got, left - got,
                                static_cast<off_t>(in_off + static_cast<loff_t>(got)));
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) errno = EIO;  // the source ends inside the chunk
      if (r <= 0) fail("read");
      got += static_cast<uint64_t>(r);
    }
    for (uint64_t put = 0; put < left;) {
      const ssize_t w = ::write(out, buf.data() + put, left - put);
      if (w < 0 && errno == EINTR) continue;
      if (w == 0) errno = ENOSPC;
      if (w <= 0) fail("write (disk full?)");
      put += static_cast<uint64_t>(w);
    }
    left = 0;
  }
  if (::close(out) != 0)
    throw std::runtime_error(path.string() + ": close: " + std::strerror(errno));
  std::atomic_ref<uint64_t>(bytes_written_).fetch_add(size);
}

void ZarrArrayWriter::write_chunk(uint64_t index, const void* data, uint64_t rows) const {
  if (options_.shuffle_zstd)
    throw std::logic_error(dir_.string() + ": chunks of a shuffle + zstd array arrive encoded");
  const size_t chunk_bytes = row_bytes_ * options_.chunk_rows;
  const void* src = data;
  std::vector<uint8_t> padded;
  if (rows < options_.chunk_rows) {
    padded.assign(chunk_bytes, 0);
    std::memcpy(padded.data(), data, rows * row_bytes_);
    src = padded.data();
  }
  std::vector<uint8_t> out(chunk_bytes + BLOSC_MAX_OVERHEAD);
  const int n =
      blosc_compress_ctx(options_.clevel, options_.shuffle, dtype_size(options_.dtype), chunk_bytes,
                         src, out.data(), out.size(), options_.cname.c_str(), 0, 1);
  if (n <= 0)
    throw std::runtime_error(dir_.string() + ": Blosc compression failed (" + options_.cname + ")");
  const auto path = chunk_path(index);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(out.data()), n);
  if (!f) throw std::runtime_error(path.string() + ": write failed (disk full?)");
  std::atomic_ref<uint64_t>(bytes_written_).fetch_add(static_cast<uint64_t>(n));
}

void ZarrArrayWriter::append(const void* rows, uint64_t n) {
  const auto* p = static_cast<const uint8_t*>(rows);
  while (n > 0) {
    const uint64_t in_chunk = rows_ % options_.chunk_rows;
    const uint64_t take = std::min(n, options_.chunk_rows - in_chunk);
    pending_.insert(pending_.end(), p, p + take * row_bytes_);
    p += take * row_bytes_;
    rows_ += take;
    n -= take;
    if (rows_ % options_.chunk_rows == 0) {
      write_chunk(rows_ / options_.chunk_rows - 1, pending_.data(), options_.chunk_rows);
      pending_.clear();
    }
  }
}

void ZarrArrayWriter::finish(int64_t total_rows) {
  if (!pending_.empty()) {
    write_chunk(rows_ / options_.chunk_rows, pending_.data(), rows_ % options_.chunk_rows);
    pending_.clear();
  }
  const uint64_t n = total_rows >= 0 ? static_cast<uint64_t>(total_rows) : rows_;
  nlohmann::json shape = nlohmann::json::array({n}),
                 chunks = nlohmann::json::array({options_.chunk_rows});
  for (uint64_t d : options_.row_shape) {
    shape.push_back(d);
    chunks.push_back(d);
  }
  const nlohmann::json compressor = options_.shuffle_zstd
                                        ? nlohmann::json{{"id", "zstd"}, {"level", options_.clevel}}
                                        : nlohmann::json{{"blocksize", 0},
                                                         {"clevel", options_.clevel},
                                                         {"cname", options_.cname},
                                                         {"id", "blosc"},
                                                         {"shuffle", options_.shuffle}};
  const nlohmann::json filters =
      options_.shuffle_zstd ? nlohmann::json::array({{{"elementsize", dtype_size(options_.dtype)},
                                                      {"id", "shuffle"}}})
                            : nlohmann::json(nullptr);
  nlohmann::json meta = {{"chunks", chunks},
                         {"compressor", compressor},
                         {"dtype", dtype_name(options_.dtype)},
                         {"filters", filters},
                         {"order", "C"},
                         {"shape", shape},
                         {"zarr_format", 2}};
  if (options_.dtype == ZarrDtype::kInt64 || options_.dtype == ZarrDtype::kUint8)
    meta["fill_value"] = 0;
  else
    meta["fill_value"] = 0.0;
  write_text(dir_ / ".zarray", zarr_json(meta));
}

}  // namespace omnidp::converters
