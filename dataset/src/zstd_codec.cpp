#include "zstd_codec.hpp"

#include <zstd.h>

#include <cstring>
#include <memory>

namespace omnidp::dataset::detail {
namespace {

constexpr int kDefaultLevel = 3;

// One context per thread: creating a context costs more than compressing a 48 kB chunk.
struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};
ZSTD_CCtx* thread_cctx() {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  return cctx.get();
}
ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  return dctx.get();
}

size_t compress(size_t cd_nelmts, const unsigned cd_values[], size_t nbytes, size_t* buf_size,
                void** buf) {
  int level = cd_nelmts > 0 ? static_cast<int>(cd_values[0]) : kDefaultLevel;
  if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel() || level == 0) level = kDefaultLevel;
  const size_t bound = ZSTD_compressBound(nbytes);
  void* out = H5allocate_memory(bound, false);
  if (out == nullptr) return 0;
  ZSTD_CCtx* cctx = thread_cctx();
  const size_t n = cctx ? ZSTD_compressCCtx(cctx, out, bound, *buf, nbytes, level) : 0;
  if (cctx == nullptr || ZSTD_isError(n)) {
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
    nullptr,
    zstd_filter,
};

}  // namespace omnidp::dataset::detail
