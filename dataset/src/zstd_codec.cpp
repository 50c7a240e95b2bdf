#include "zstd_codec.hpp"

#include <zstd.h>

#include <cstring>
#include <memory>

namespace omnidp::dataset::detail {
namespace {
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
}  // namespace

ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  return dctx.get();
}

namespace {

constexpr int kDefaultLevel = 3;

// One context per thread: creating a context costs more than compressing a 48 kB chunk.
struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
ZSTD_CCtx* thread_cctx() {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  return cctx.get();
}

// After the shuffle filter a chunk is `typesize` byte planes one after another, each with its
// own statistics (sign/exponent bytes vs noisy low mantissa bytes). Ending a zstd block at each
// plane boundary gives each plane its own entropy tables: ~4 % smaller for float32 LiDAR data
// at the same speed, and still one standard zstd frame any decoder reads.
size_t compress_planes(ZSTD_CCtx* cctx, int level, const void* src, size_t nbytes, void* dst,
                       size_t cap, size_t typesize) {
  ZSTD_CCtx_reset(cctx, ZSTD_reset_session_only);
  if (ZSTD_isError(ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level)) ||
      ZSTD_isError(ZSTD_CCtx_setPledgedSrcSize(cctx, nbytes)))
    return 0;
  const size_t plane = nbytes / typesize;
  ZSTD_outBuffer out{dst, cap, 0};
  for (size_t p = 0; p < typesize; ++p) {
    ZSTD_inBuffer in{static_cast<const char*>(src) + p * plane, plane, 0};
    const auto mode = p + 1 == typesize ? ZSTD_e_end : ZSTD_e_flush;
    size_t remaining;
    do {
      remaining = ZSTD_compressStream2(cctx, &out, &in, mode);
      if (ZSTD_isError(remaining)) return 0;
    } while (remaining != 0 && out.pos < out.size);
    if (remaining != 0) return 0;
  }
  return out.pos;
}

size_t compress(size_t cd_nelmts, const unsigned cd_values[], size_t nbytes, size_t* buf_size,
                void** buf) {
  int level = cd_nelmts > 0 ? static_cast<int>(cd_values[0]) : kDefaultLevel;
  if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel() || level == 0) level = kDefaultLevel;
  const size_t typesize = cd_nelmts > 1 ? cd_values[1] : 1;
  const size_t bound = ZSTD_compressBound(nbytes);
  void* out = H5allocate_memory(bound, false);
  if (out == nullptr) return 0;
  ZSTD_CCtx* cctx = thread_cctx();
  size_t n = 0;
  if (cctx != nullptr) {
    const bool planes =
        typesize > 1 && typesize <= 16 && nbytes % typesize == 0 && nbytes / typesize >= 1024;
    n = planes ? compress_planes(cctx, level, *buf, nbytes, out, bound, typesize)
               : ZSTD_compressCCtx(cctx, out, bound, *buf, nbytes, level);
  }
  if (cctx == nullptr || n == 0 || ZSTD_isError(n)) {
    H5free_memory(out);
    return 0;
  }
  H5free_memory(*buf);
  *buf = out;
  *buf_size = bound;
  return n;
}

// Streams when the frame does not state its size (frames written by other zstd encoders).
size_t decompress_unknown_size(size_t nbytes, size_t* buf_size, void** buf) {
  ZSTD_DCtx* dctx = thread_dctx();
  if (dctx == nullptr) return 0;
  ZSTD_DCtx_reset(dctx, ZSTD_reset_session_only);
  size_t cap = nbytes * 4 + 4096;
  auto* out = static_cast<char*>(H5allocate_memory(cap, false));
  if (out == nullptr) return 0;
  ZSTD_inBuffer in{*buf, nbytes, 0};
  ZSTD_outBuffer ob{out, cap, 0};
  while (true) {
    const size_t r = ZSTD_decompressStream(dctx, &ob, &in);
    if (ZSTD_isError(r)) break;
    if (r == 0) {  // frame complete
      H5free_memory(*buf);
      *buf = out;
      *buf_size = cap;
      return ob.pos;
    }
    if (in.pos == in.size && ob.pos < ob.size) break;  // truncated input
    if (ob.pos == ob.size) {
      const size_t bigger = cap * 2;
      auto* grown = static_cast<char*>(H5resize_memory(out, bigger));
      if (grown == nullptr) break;
      out = grown;
      cap = bigger;
      ob.dst = out;
      ob.size = cap;
    }
  }
  H5free_memory(out);
  return 0;
}

size_t decompress(size_t nbytes, size_t* buf_size, void** buf) {
  const unsigned long long size = ZSTD_getFrameContentSize(*buf, nbytes);
  if (size == ZSTD_CONTENTSIZE_ERROR) return 0;
  if (size == ZSTD_CONTENTSIZE_UNKNOWN) return decompress_unknown_size(nbytes, buf_size, buf);
  // An absurd stated size from a corrupt header must fail cleanly, not exhaust memory.
  if (size > (1ull << 32)) return 0;
  const size_t alloc = size == 0 ? 1 : static_cast<size_t>(size);
  void* out = H5allocate_memory(alloc, false);
  if (out == nullptr) return 0;
  ZSTD_DCtx* dctx = thread_dctx();
  const size_t n = dctx ? ZSTD_decompressDCtx(dctx, out, alloc, *buf, nbytes) : 0;
  if (dctx == nullptr || ZSTD_isError(n) || n != size) {
    H5free_memory(out);
    return 0;
  }
  H5free_memory(*buf);
  *buf = out;
  *buf_size = alloc;
  return n;
}

// Records the element size as cd_values[1] (cd_values[0] stays the level, as hdf5plugin reads it).
herr_t set_local(hid_t dcpl, hid_t type, hid_t) {
  unsigned flags = 0;
  size_t n = 8;
  unsigned values[8] = {};
  if (H5Pget_filter_by_id2(dcpl, 32015, &flags, &n, values, 0, nullptr, nullptr) < 0) return -1;
  if (n < 1) values[0] = kDefaultLevel;
  const size_t size = H5Tget_size(type);
  if (size == 0) return -1;
  values[1] = static_cast<unsigned>(size);
  return H5Pmodify_filter(dcpl, 32015, flags, 2, values);
}

size_t zstd_filter(unsigned int flags, size_t cd_nelmts, const unsigned int cd_values[],
                   size_t nbytes, size_t* buf_size, void** buf) {
  if (flags & H5Z_FLAG_REVERSE) return decompress(nbytes, buf_size, buf);
  return compress(cd_nelmts, cd_values, nbytes, buf_size, buf);
}

}  // namespace

const H5Z_class2_t kZstdFilterClass = {
    H5Z_CLASS_T_VERS,
    static_cast<H5Z_filter_t>(32015),
    1,
    1,
    "Zstandard (omnidp)",
    nullptr,
    set_local,
    zstd_filter,
};

}  // namespace omnidp::dataset::detail
